#!/usr/bin/env python3
"""scripts/function_lengths.py [--max N] [DIR…]: the functions of src/ (or DIR…) longer than N
lines (default 70), longest first, from Universal Ctags' definitions and their end lines. Exits 1
when there is one: CI holds src/ to it (.ci/run)."""
import argparse
import json
import subprocess
import sys

parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
parser.add_argument("--max", type=int, default=70, help="the most lines a function may have")
parser.add_argument("--all", action="store_true", help="list every function, not only the long")
parser.add_argument("dirs", nargs="*", default=["src"])
args = parser.parse_args()

out = subprocess.run(
    ["ctags", "-R", "--languages=C++", "--kinds-C++=f", "--fields=+ne", "--output-format=json",
     "-f", "-", *args.dirs], check=True, capture_output=True, text=True).stdout
functions = []
for line in out.splitlines():
    tag = json.loads(line)
    if "end" not in tag:
        continue
    lines = tag["end"] - tag["line"] + 1
    name = tag["name"] if "scope" not in tag else f'{tag["scope"]}::{tag["name"]}'
    functions.append((lines, f'{tag["path"]}:{tag["line"]}', name))
functions.sort(reverse=True)
long = [f for f in functions if f[0] > args.max]
for lines, where, name in functions if args.all else long:
    print(f"{lines:5d}  {where}  {name}")
if long:
    print(f"{len(long)} function(s) over {args.max} lines", file=sys.stderr)
sys.exit(1 if long else 0)
