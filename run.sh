#!/usr/bin/env bash
# ./run.sh [ARGS…]: install what is missing, build, then run `shadelab ARGS…`.
# With no arguments: render the built-in default scene to out/default.png.
# ./run.sh bench: run the quick benchmark suite (docs/performance.md, "Benchmarks").
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup.sh
shadelab_install_missing
shadelab_build

if [ $# -eq 0 ]; then
  mkdir -p out
  set -- render -o out/default.png
fi
if [ "$1" = bench ]; then
  shift
  exec bench/run_bench.sh "$@"
fi
exec build/shadelab "$@"
