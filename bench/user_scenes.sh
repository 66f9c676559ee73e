#!/usr/bin/env bash
# bench/user_scenes.sh MESH… : the targets on meshes the project does not contain. Each mesh is
# framed in a 1920×1080 scene (eye on +z, 35° fov, two lights, plastic), then
#   1. shadelab_bench --scene: the floor's variants, both cores in every mode and llvmpipe's
#      Gouraud and Phong, 2 threads, and Gouraud and the floor at 1 thread (medians of 5,
#      interleaved, one run);
#   2. shadelab render --repeat 6 --stats (steady state) and a single still (seconds.render),
#      5 runs each, medians — so that still ÷ warm is a user's number too.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || { echo "usage: bench/user_scenes.sh MESH…" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
scenes=()
for mesh in "$@"; do
  name="$(basename "${mesh%.*}")"
  printf '[[objects]]\nmesh = "%s"\n' "$(realpath "$mesh")" >"$work/probe.toml"
  bounds="$(build/shadelab info "$work/probe.toml" | sed -n 's/^bounds *//p')"
  python3 - "$bounds" "$(realpath "$mesh")" >"$work/$name.toml" <<'PY'
import re, sys
lo, hi = [list(map(float, m.split(", "))) for m in re.findall(r"\(([^)]*)\)", sys.argv[1])]
c = [(a + b) / 2 for a, b in zip(lo, hi)]
r = max(b - a for a, b in zip(lo, hi)) / 2
print(f"""ambient = [0.08, 0.08, 0.08]
[camera]
eye = [{c[0]}, {c[1] + 0.3 * r}, {c[2] + 3.4 * r}]
look_at = [{c[0]}, {c[1]}, {c[2]}]
fov_y = 35
[image]
width = 1920
height = 1080
[materials.plastic]
ka = [0.6, 0.5, 0.4]
kd = [0.6, 0.5, 0.4]
ks = [0.4, 0.4, 0.4]
ns = 32
[[lights]]
position = [{c[0] + 4 * r}, {c[1] + 6 * r}, {c[2] + 6 * r}]
[[lights]]
type = "directional"
direction = [1, 0.2, -1]
intensity = [0.3, 0.35, 0.45]
[[objects]]
mesh = "{sys.argv[2]}"
material = "plastic"
""")
PY
  scenes+=(--scene "$work/$name.toml")
done
build/bench/shadelab_bench "${scenes[@]}" --benchmark_repetitions=5 \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true \
  --benchmark_min_time=0.05 --benchmark_out="$work/bench.json" --benchmark_out_format=json >/dev/null
/usr/bin/python3 - "$work/bench.json" <<'PY'
import json, re, sys
sys.path.insert(0, "bench")
from summarize import load
_, t, c = load(sys.argv[1])
labels = sorted({n.split("/")[1] for n in t if n.startswith("render/")})
print("| mesh | triangles | floor (variant) | flat ÷ floor | gouraud ÷ floor | phong ÷ floor | 1 ÷ 2 threads, ray-cast gouraud | 1 ÷ 2 threads, floor |")
print("|---|---|---|---|---|---|---|---|")
for l in labels:
    fk = next(n for n in t if re.match(rf"floor/{l}/[^/]+/threads:2$", n))
    res = fk.split("/")[2]
    f = t[fk]
    r = lambda m: t[f"render/{l}/{m}/{res}/raycast/threads:2"] / f
    tri = int(c[f"render/{l}/flat/{res}/raycast/threads:2"]["triangles"])
    g1 = t[f"render/{l}/gouraud/{res}/raycast/threads:1"] / t[f"render/{l}/gouraud/{res}/raycast/threads:2"]
    f1 = t[f"floor/{l}/{res}/threads:1"] / f
    print(f"| {l} | {tri:,} | {f:.2f} ms ({c[fk]['variant'].replace('/', ' ')}) | {r('flat'):.2f} | {r('gouraud'):.2f} | {r('phong'):.2f} | {g1:.2f} | {f1:.2f} |")
print()
print("| mesh | scanline gouraud ÷ llvmpipe gouraud | scanline phong ÷ llvmpipe GLSL phong |")
print("|---|---|---|")
for l in labels:
    res = next(n for n in t if re.match(rf"floor/{l}/[^/]+/threads:2$", n)).split("/")[2]
    cell = lambda m: (f"{t[f'render/{l}/{m}/{res}/scanline/threads:2']:.2f} / {t[f'llvmpipe/{l}/{m}/{res}']:.2f} ms = "
                      f"{t[f'render/{l}/{m}/{res}/scanline/threads:2'] / t[f'llvmpipe/{l}/{m}/{res}']:.2f}"
                      if f"llvmpipe/{l}/{m}/{res}" in t else "—")
    print(f"| {l} | {cell('gouraud')} | {cell('phong')} |")
PY
median_ms() { python3 -c 'import statistics,sys; print("%.1f" % (1e3 * statistics.median(map(float, sys.argv[1:]))))' "$@"; }
field() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["seconds"][sys.argv[2]])' "$1" "$2"; }
echo
echo "| mesh | mode | still seconds.render | warm (--repeat 6 median) | still ÷ warm | still, --threads 1 ÷ 2 |"
echo "|---|---|---|---|---|---|"
for mesh in "$@"; do
  name="$(basename "${mesh%.*}")"
  for mode in flat gouraud phong; do
    still=() warm=() one=()
    args=("$work/$name.toml" -q --shading "$mode" -o "$work/x.png")
    for _ in 1 2 3 4 5; do
      build/shadelab render "${args[@]}" --stats "$work/s.json"
      still+=("$(field "$work/s.json" render)")
      build/shadelab render "${args[@]}" --stats "$work/w.json" --repeat 6
      warm+=("$(field "$work/w.json" render)")
      build/shadelab render "${args[@]}" --stats "$work/o.json" --threads 1
      one+=("$(field "$work/o.json" render)")
    done
    s=$(median_ms "${still[@]}") w=$(median_ms "${warm[@]}") o=$(median_ms "${one[@]}")
    echo "| $name | $mode | $s ms | $w ms | $(python3 -c "print(f'{$s / $w:.2f}')") | $(python3 -c "print(f'{$o / $s:.2f}')") |"
  done
done
