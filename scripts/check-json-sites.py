#!/usr/bin/env python3
"""Every JSON text EasyREG parses or prints goes through include/easyreg/io/json_text.hpp.

A raw nlohmann::json::parse has no nesting bound (copying or dumping 100,000 nested brackets
overflows the stack) and a raw dump() throws on invalid UTF-8 (a Latin-1 file name). This
check (a ctest test) fails on any new raw call, so the class of bug cannot come back.
Usage: check-json-sites.py [SOURCE_DIR]
"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
RAW = re.compile(r"json::parse\(|\.dump\(")
# The helper itself; and sites owned by the network/session work, still to move onto the helper.
ALLOWED = {
    "src/io/json_text.cpp",
}
bad = []
for sub in ("src", "apps", "include"):
    for path in sorted((root / sub).rglob("*")):
        if path.suffix not in (".cpp", ".hpp"):
            continue
        rel = path.relative_to(root).as_posix()
        if rel in ALLOWED:
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if RAW.search(line) and not line.lstrip().startswith("//"):
                bad.append(f"{rel}:{n}: {line.strip()}")
if bad:
    print("raw JSON parse/dump (use parse_json / parse_json_or_discarded / dump_json from "
          "easyreg/io/json_text.hpp):")
    print("\n".join(bad))
    sys.exit(1)
print("every JSON parse and dump goes through json_text.hpp")
