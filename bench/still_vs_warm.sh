#!/usr/bin/env bash
# bench/still_vs_warm.sh [OTHER_SHADELAB]: a single still's frame against a warm one, as a user
# meets them. Per scene (the bunny; a 16k-triangle sphere) and mode, medians of 5 runs of
#   shadelab render SCENE -q --width 1920 --height 1080 --shading MODE --stats s.json
# (seconds.render and seconds.setup of the still, and the process's wall time), and of the same
# with --repeat 6 (the warm median). With OTHER_SHADELAB, that binary's still and wall too
# (e.g. a build of an earlier commit).
set -euo pipefail
cd "$(dirname "$0")/.."
exe="$PWD/build/shadelab"
other="${1:-}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
sed "s|mesh = \"models/|mesh = \"$PWD/scenes/models/|" scenes/bunny.toml >"$work/bunny.toml"
printf '[camera]\neye = [0, 0, 3.2]\n[[lights]]\nposition = [2, 3, 4]\n[[objects]]\nshape = "sphere"\nstacks = 64\nslices = 128\n' \
  >"$work/sphere16k.toml"
median_ms() { python3 -c 'import statistics,sys; print("%.1f" % (1e3 * statistics.median(map(float, sys.argv[1:]))))' "$@"; }
field() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["seconds"][sys.argv[2]])' "$1" "$2"; }
# wall seconds of one render, its stats in $work/s.json
timed() { local a b; a=$(date +%s.%N); "$@"; b=$(date +%s.%N); python3 -c "print($b - $a)"; }
printf '%-10s %-8s %10s %10s %10s %8s %10s %12s %12s\n' scene mode still setup warm ratio wall other other_wall
for scene in bunny sphere16k; do
  for mode in flat gouraud phong; do
    still=() setup=() warm=() wall=() ostill=() owall=()
    args=("$work/$scene.toml" -q --width 1920 --height 1080 --shading "$mode" -o "$work/x.png")
    for _ in 1 2 3 4 5; do
      wall+=("$(timed "$exe" render "${args[@]}" --stats "$work/s.json")")
      still+=("$(field "$work/s.json" render)") setup+=("$(field "$work/s.json" setup)")
      "$exe" render "${args[@]}" --stats "$work/w.json" --repeat 6
      warm+=("$(field "$work/w.json" render)")
      if [ -n "$other" ]; then
        owall+=("$(timed "$other" render "${args[@]}" --stats "$work/o.json")")
        ostill+=("$(field "$work/o.json" render)")
      fi
    done
    s=$(median_ms "${still[@]}") w=$(median_ms "${warm[@]}") o1=- o2=-
    [ -n "$other" ] && o1="$(median_ms "${ostill[@]}") ms" o2="$(median_ms "${owall[@]}") ms"
    printf '%-10s %-8s %8s ms %8s ms %8s ms %8.2f %8s ms %12s %12s\n' "$scene" "$mode" "$s" \
      "$(median_ms "${setup[@]}")" "$w" "$(python3 -c "print($s / $w)")" "$(median_ms "${wall[@]}")" \
      "$o1" "$o2"
  done
done
