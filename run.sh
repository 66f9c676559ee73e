#!/usr/bin/env bash
# ./run.sh [ARGS…]: install what is missing, build, then run `shadelab ARGS…` in the directory
# it was called from, so that paths given to it are the caller's.
# With no arguments: render the built-in default scene to out/default.png in the repository.
# ./run.sh bench: run the quick benchmark suite (docs/performance.md, "Benchmarks").
set -euo pipefail
caller="$PWD"
repo="$(cd "$(dirname "$0")" && pwd)"
cd "$repo"
source scripts/setup.sh
shadelab_install_missing
shadelab_build

if [ $# -eq 0 ]; then
  mkdir -p out
  exec build/shadelab render -o out/default.png
fi
if [ "$1" = bench ]; then
  shift
  exec bench/run_bench.sh "$@"
fi
cd "$caller"
exec "$repo/build/shadelab" "$@"
