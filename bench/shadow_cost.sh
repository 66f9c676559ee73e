#!/usr/bin/env bash
# bench/shadow_cost.sh [MESH…]: what shadows cost each core, on models the bench has not seen
# (default: scenes/models/wuson.stl and the bunny). Per model, core and mode, the warm frame of
#   shadelab render MESH --ground -q --width 1280 --height 720 --shading MODE --repeat 11
# (the median of frames 2…11, from --stats), with and without --shadows (the rig's key light),
# medians of 3 runs each, taken in turns; the ratio is shadowed ÷ unshadowed. The scanline
# core's maps are 2048² a face (a cube: the key is a point light), and 1024² beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
exe="$PWD/build/shadelab"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
meshes=("$@")
[ ${#meshes[@]} -eq 0 ] && meshes=(scenes/models/wuson.stl scenes/models/bunny.off)
median_ms() { python3 -c 'import statistics,sys; print("%.1f" % (1e3 * statistics.median(map(float, sys.argv[1:]))))' "$@"; }
render_s() { "$exe" render "$@" -q --stats "$work/s.json" -o "$work/x.png" &&
  python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["seconds"]["render"])' "$work/s.json"; }
# Which CPU and kernels the figures are of (the ray-cast core's cost is Embree's kernels').
echo "shadow_cost: $(lscpu | sed -n 's/^Model name: *//p'); $("$exe" --version | sed -n 2p)"
printf '%-12s %-9s %-7s %12s %12s %7s\n' model core mode unshadowed shadowed ratio
for mesh in "${meshes[@]}"; do
  for core in raycast "scanline" "scanline --shadow-map 1024"; do
    for mode in flat gouraud phong; do
      plain=() shadowed=()
      args=("$mesh" --ground --width 1280 --height 720 --shading "$mode" --repeat 11 --core $core)
      for _ in 1 2 3; do
        plain+=("$(render_s "${args[@]}")")
        shadowed+=("$(render_s "${args[@]}" --shadows)")
      done
      p=$(median_ms "${plain[@]}") s=$(median_ms "${shadowed[@]}")
      printf '%-12s %-9s %-7s %9s ms %9s ms %7.2f\n' "$(basename "$mesh")" "${core/scanline --shadow-map /map}" \
        "$mode" "$p" "$s" "$(python3 -c "print($s / $p)")"
    done
  done
done
