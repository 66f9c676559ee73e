#!/usr/bin/env bash
# bench/curve_parse.sh: how a curve's parse grows with its control points — `shadelab info` of a
# B-spline of N points (one point a line, one radius a point, segments = 1, sides = 3 so that the
# tessellation stays within budget), for N = 62,500 … 1,000,000; the median wall time of 3 runs
# and the time per point. Linear when the last column stays flat.
set -euo pipefail
cd "$(dirname "$0")/.."
exe="$PWD/build/shadelab"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "points      median s   µs a point"
for n in 62500 125000 250000 500000 1000000; do
  python3 - "$n" "$work/c.toml" <<'PY'
import sys
n, path = int(sys.argv[1]), sys.argv[2]
with open(path, "w") as f:
    f.write('[[objects]]\nshape = "curve"\nsegments = 1\nsides = 3\npoints = [\n')
    f.write(",\n".join("  [%d.0, %g, 0.0]" % (i, (i % 2) * 0.5) for i in range(n)))
    f.write("\n]\nradius = [" + ", ".join("0.1" for _ in range(n)) + "]\n")
PY
  times=()
  for r in 1 2 3; do
    a=$(date +%s.%N); "$exe" info "$work/c.toml" >/dev/null; b=$(date +%s.%N)
    times+=("$(python3 -c "print($b - $a)")")
  done
  python3 -c 'import statistics,sys; n=int(sys.argv[1]); m=statistics.median(map(float, sys.argv[2:])); print("%-10d  %8.3f   %8.2f" % (n, m, 1e6*m/n))' "$n" "${times[@]}"
done
