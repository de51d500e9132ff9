#!/usr/bin/env python3
"""Checks that no file includes another library's private header, and that every EasyREG
static library declares (directly or through its PUBLIC/PRIVATE
dependencies) each other EasyREG library whose symbols it uses. A library that works only
because every executable happens to link everything is reported, naming the symbol.

Usage: scripts/check-link-deps.py BUILD_DIR   (after a build: reads the target graph CMake
writes to BUILD_DIR/easyreg-link-graph.txt, and runs nm on the archives). ctest runs it."""
import collections
import re
import subprocess
import sys
from pathlib import Path


def symbols(archive: Path, defined: bool) -> set[str]:
    """Mangled names (no spaces), so each nm line splits cleanly."""
    flag = "--defined-only" if defined else "--undefined-only"
    out = subprocess.run(["nm", flag, "--format=posix", str(archive)], capture_output=True, text=True).stdout
    names = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 2 or line.endswith(":"):
            continue
        name, kind = parts[0], parts[1]
        if defined and kind in ("T", "D", "B", "R", "W", "V", "u"):
            names.add(name)
        elif not defined and kind in ("U",):
            names.add(name)
    return names


def demangle(name: str) -> str:
    return subprocess.run(["c++filt", name], capture_output=True, text=True).stdout.strip()


def main() -> int:
    build = Path(sys.argv[1] if len(sys.argv) > 1 else "build")
    graph = collections.defaultdict(set)
    for line in (build / "easyreg-link-graph.txt").read_text().splitlines():
        lib, _, deps = line.partition(":")
        graph[lib.strip()] = set(re.findall(r"easyreg_[a-z_]+", deps))
    archives = {lib: build / "src" / f"lib{lib}.a" for lib in graph if (build / "src" / f"lib{lib}.a").exists()}
    defined = {lib: symbols(a, True) for lib, a in archives.items()}

    def closure(lib: str) -> set[str]:
        seen, todo = set(), [lib]
        while todo:
            x = todo.pop()
            if x in seen:
                continue
            seen.add(x)
            todo.extend(graph.get(x, ()))
        return seen

    problems = 0
    for lib, archive in sorted(archives.items()):
        allowed = closure(lib)
        for sym in sorted(symbols(archive, False)):
            owners = [o for o, d in defined.items() if sym in d]
            if owners and not any(o in allowed for o in owners):
                print(f"{lib} uses {demangle(sym)} from {', '.join(owners)} without linking it")
                problems += 1
    # No file reaches into another library's private headers: quoted includes are either the
    # public API ("easyreg/...") or a header beside the file (or an internal header target's).
    source = Path(__file__).resolve().parent.parent / "src"
    for f in sorted(source.rglob("*.[ch]pp")):
        for n, line in enumerate(f.read_text().splitlines(), 1):
            m = re.match(r'\s*#include "([^"]+)"', line)
            if m and not m.group(1).startswith("easyreg/") and ("/" in m.group(1) or not (
                    (f.parent / m.group(1)).exists() or m.group(1) == "pcl_convert.hpp")):
                print(f"{f.relative_to(source.parent)}:{n} includes {m.group(1)}, another library's private header")
                problems += 1
    print(f"{len(archives)} libraries checked, {problems} undeclared uses or private includes")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
