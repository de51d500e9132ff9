#!/bin/sh
# Builds the EasyREG C# client library and its console test program with Mono's mcs.
# Usage: clients/csharp/build.sh OUTDIR   (C# 7.2, .NET Standard 2.0 API surface)
set -eu
if [ $# -ne 1 ]; then
    echo "usage: $0 OUTDIR" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
out=$1
mkdir -p "$out"
mcs -langversion:7.2 -optimize+ -warnaserror+ -target:library -out:"$out/EasyReg.Client.dll" "$here"/EasyReg.Client/*.cs
mcs -langversion:7.2 -target:exe -r:"$out/EasyReg.Client.dll" -out:"$out/EasyReg.Client.Tests.exe" "$here"/EasyReg.Client.Tests/*.cs
