#!/usr/bin/python3
"""Compile time of every translation unit of a configured build, one at a time, slowest first.

Reads the build's compile_commands.json (CMAKE_EXPORT_COMPILE_COMMANDS is on), runs each command again with its
output sent to a scratch file (the build's own objects are not touched), and prints each unit's wall time, its
target and the sources it holds (a unity batch holds several). --flags replaces the optimization level, to measure
what -O2 would cost against -O3 on the same units.

Usage: /usr/bin/python3 bench/compile_times.py [--build build/release] [--only emff.dir,emff_tests.dir]
                                              [--flags -O2] [--json FILE]
"""
import argparse
import json
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile
import time


def sources_of(unit):
    """The source files a unity batch includes, or the unit itself."""
    path = pathlib.Path(unit)
    if "Unity" not in path.parts:
        return [path.name]
    return [pathlib.Path(m).name for m in re.findall(r'#include "([^"]+)"', path.read_text())]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build/release")
    parser.add_argument("--only", default="", help="comma-separated parts of the object path to keep")
    parser.add_argument("--flags", default="", help="replace -O<n> in every command by this, e.g. -O2")
    parser.add_argument("--json", help="also write the table here")
    args = parser.parse_args()
    commands = json.loads((pathlib.Path(args.build) / "compile_commands.json").read_text())
    keep = [k for k in args.only.split(",") if k]
    rows = []
    with tempfile.TemporaryDirectory(prefix="emff_compile_times_") as scratch:
        for entry in commands:
            argv = shlex.split(entry["command"])
            out = argv.index("-o")
            target = argv[out + 1]
            if keep and not any(k in target for k in keep):
                continue
            argv[out + 1] = str(pathlib.Path(scratch) / "unit.o")
            if args.flags:
                argv = [args.flags if re.fullmatch(r"-O[0-3sg]", a) else a for a in argv]
            start = time.perf_counter()
            done = subprocess.run(argv, cwd=entry["directory"], capture_output=True, text=True)
            elapsed = time.perf_counter() - start
            if done.returncode != 0:
                sys.exit(f"compile_times: {entry['file']} failed:\n{done.stderr[-3000:]}")
            rows.append({"seconds": elapsed, "object": target, "sources": sources_of(entry["file"])})
    rows.sort(key=lambda r: -r["seconds"])
    total = sum(r["seconds"] for r in rows)
    for r in rows:
        print(f"{r['seconds']:7.1f} s  {r['object']}: {' '.join(r['sources'])}")
    print(f"{total:7.1f} s  in all, {len(rows)} units{' with ' + args.flags if args.flags else ''}")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"flags": args.flags, "total_s": total, "units": rows},
                                                      indent=2) + "\n")


if __name__ == "__main__":
    main()
