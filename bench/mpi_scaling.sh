#!/usr/bin/env bash
# bench/mpi_scaling.sh [RUNS]: a still over ranks, as `mpirun -n R shadelab render` meets it:
# scenes/bunny.toml at 1920×1080, 64 spp (SPP=…), each rank one thread (--threads 1), R = 1 (no mpirun),
# 2 and 3 (oversubscribed on this 2-core machine), and one process with 2 threads beside them.
# Medians of RUNS (default 3) wall-clock runs, interleaved. Sets OpenMPI's run-as-root
# variables for its own mpirun only.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-3}"
exe="$PWD/build/shadelab"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
args=(render scenes/bunny.toml -q --width 1920 --height 1080 --spp "${SPP:-64}" -o "$work/x.png")
mpi=(env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe)
wall() { local a b; a=$(date +%s.%N); "$@" >/dev/null; b=$(date +%s.%N); python3 -c "print($b - $a)"; }
declare -A t
for _ in $(seq "$runs"); do
  t[1x1]+=" $(wall "$exe" "${args[@]}" --threads 1)"
  t[2x1]+=" $(wall "${mpi[@]}" -n 2 "$exe" "${args[@]}" --threads 1)"
  t[3x1]+=" $(wall "${mpi[@]}" -n 3 "$exe" "${args[@]}" --threads 1)"
  t[1x2]+=" $(wall "$exe" "${args[@]}" --threads 2)"
done
median() { python3 -c 'import statistics,sys; print("%.2f" % statistics.median(map(float, sys.argv[1:])))' "$@"; }
base=$(median ${t[1x1]})
echo "| ranks × threads | wall (s) | speed-up over 1 × 1 |"
echo "|---|---|---|"
for k in 1x1 2x1 3x1 1x2; do
  m=$(median ${t[$k]})
  echo "| ${k/x/ × } | $m | $(python3 -c "print('%.2f' % ($base / $m))") |"
done
