#!/usr/bin/env python3
"""scripts/check_layers.py: every #include "…" in src/, include/ and python/ against the layer
order that docs/DESIGN.md's Layout draws. A file may include its own layer and the layers below
it; an include of a layer above is listed and the script exits 1 (.ci/run runs it).

The order is read from the first fenced block under "## Layout": each line that starts with a
folder name (" cli/ …") is a layer, top to bottom. A line after the last layer of the stack that
says "built from a/ and b/" is a program of its own that may include those layers alone. The
installed headers (include/shadelab/) sit in the layer the table under the block names."""
import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
design = (root / "docs/DESIGN.md").read_text()
layout = design.split("## Layout", 1)[1]
block = layout.split("```", 2)[1]

stack, apart = [], {}
for line in block.splitlines():
    m = re.match(r"^ (\w+)/\s", line)
    if not m:
        continue
    built = re.search(r"built from ((?:\w+/(?:,| and )?\s*)+)", line)
    if built:
        apart[m.group(1)] = re.findall(r"(\w+)/", built.group(1))
    else:
        stack.append(m.group(1))
rank = {name: len(stack) - i for i, name in enumerate(stack)}  # higher: nearer the top

# The installed headers' layers: "| `a.h`, `b.h` | layer |" cells of the table after the block.
header_layer = {}
for row in layout.split("```", 2)[2].splitlines():
    if not row.startswith("|"):
        if header_layer:
            break
        continue
    cells = [c.strip() for c in row.strip("|").split("|")]
    for names, layer in zip(cells[0::3], cells[1::3]):
        for h in re.findall(r"`([\w.]+\.h)`", names):
            header_layer[h] = layer.split()[0] if layer else layer

def layer_of(path: pathlib.Path):
    rel = path.relative_to(root)
    parts = rel.parts
    if parts[0] == "python":
        return "python"
    if parts[0] == "include":
        return header_layer.get(parts[-1])
    return parts[1] if len(parts) > 2 else None

def target_layer(include: str, source: pathlib.Path):
    if include.startswith("shadelab/"):
        return header_layer.get(include.split("/", 1)[1], "?" + include)
    first = include.split("/", 1)[0]
    if "/" in include and (first in rank or first in apart):
        return first
    return layer_of(source)  # a header beside the file: its own layer

problems = []
files = [p for d in ("src", "include", "python") for p in (root / d).rglob("*")
         if p.suffix in (".h", ".cpp")]
for f in sorted(files):
    mine = layer_of(f)
    if mine is None:
        problems.append(f"{f.relative_to(root)}: in no layer of docs/DESIGN.md")
        continue
    for n, line in enumerate(f.read_text().splitlines(), 1):
        m = re.match(r'\s*#\s*include\s+"([^"]+)"', line)
        if not m:
            continue
        theirs = target_layer(m.group(1), f)
        where = f"{f.relative_to(root)}:{n}: {m.group(1)}"
        if theirs is None or theirs.startswith("?"):
            problems.append(f"{where}: an installed header in no layer of docs/DESIGN.md's table")
        elif mine in apart:
            if theirs != mine and theirs not in apart[mine]:
                problems.append(f"{where}: {mine}/ is built from {', '.join(apart[mine])} alone")
        elif theirs in apart:
            problems.append(f"{where}: {theirs}/ is a program of its own, not a layer below {mine}/")
        elif mine not in rank:
            problems.append(f"{where}: {mine}/ is in no layer of docs/DESIGN.md")
        elif rank[theirs] > rank[mine]:
            problems.append(f"{where}: {mine}/ includes {theirs}/, a layer above it")
for p in problems:
    print(p)
if problems:
    print(f"{len(problems)} include(s) against docs/DESIGN.md's layer order", file=sys.stderr)
sys.exit(1 if problems else 0)
