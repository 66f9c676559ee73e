#!/usr/bin/env bash
# bench/shadow_cost.sh [MESH…]: what shadows cost each core, on models the bench has not seen
# (default: scenes/models/wuson.stl and the bunny). Per model, core and mode,
#   shadelab render MESH --ground -q --width 1280 --height 720 --shading MODE --repeat 11
# with and without --shadows (the rig's key light), medians of 3 runs each, taken in turns: the
# warm frame (the median of frames 2…11, from --stats) and the first frame (the still's, cold:
# the scanline core renders its shadow maps in it and keeps them for the frames after), each
# with its ratio shadowed ÷ unshadowed. The scanline core's maps are 2048² a face (a cube: the
# key is a point light), and 1024² beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
exe="$PWD/build/shadelab"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
meshes=("$@")
[ ${#meshes[@]} -eq 0 ] && meshes=(scenes/models/wuson.stl scenes/models/bunny.off)
median_ms() { python3 -c 'import statistics,sys; print("%.1f" % (1e3 * statistics.median(map(float, sys.argv[1:]))))' "$@"; }
# "warm first" seconds of one run
render_s() { "$exe" render "$@" -q --stats "$work/s.json" -o "$work/x.png" &&
  python3 -c 'import json,sys; s = json.load(open(sys.argv[1]))["seconds"]; print(s["render"], s["render_first"])' "$work/s.json"; }
ratio() { python3 -c "print('%.2f' % ($1 / $2))"; }
# Which CPU and kernels the figures are of (the ray-cast core's cost is Embree's kernels').
echo "shadow_cost: $(lscpu | sed -n 's/^Model name: *//p'); $("$exe" --version | sed -n 2p)"
printf '%-12s %-9s %-7s %22s %7s %22s %7s\n' model core mode "warm: plain → shadowed" ratio \
  "first: plain → shadowed" ratio
for mesh in "${meshes[@]}"; do
  for core in raycast "scanline" "scanline --shadow-map 1024"; do
    for mode in flat gouraud phong; do
      plain=() plain1=() shadowed=() shadowed1=()
      args=("$mesh" --ground --width 1280 --height 720 --shading "$mode" --repeat 11 --core $core)
      for _ in 1 2 3; do
        read -r w f < <(render_s "${args[@]}"); plain+=("$w") plain1+=("$f")
        read -r w f < <(render_s "${args[@]}" --shadows); shadowed+=("$w") shadowed1+=("$f")
      done
      p=$(median_ms "${plain[@]}") s=$(median_ms "${shadowed[@]}")
      p1=$(median_ms "${plain1[@]}") s1=$(median_ms "${shadowed1[@]}")
      printf '%-12s %-9s %-7s %9s → %6s ms %7s %9s → %6s ms %7s\n' "$(basename "$mesh")" \
        "${core/scanline --shadow-map /map}" "$mode" "$p" "$s" "$(ratio "$s" "$p")" "$p1" "$s1" \
        "$(ratio "$s1" "$p1")"
    done
  done
done
