#!/usr/bin/env bash
# The quick benchmark suite (./run.sh bench): Google Benchmark JSON into bench/results/, then the
# summary of ratios, the crossover and the fitted exponents, and the plot.
#   bench/run_bench.sh [--full] [Google Benchmark flags…]
set -euo pipefail
cd "$(dirname "$0")/.."
if ! /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  source scripts/setup.sh
  SHADELAB_PACKAGES=(python3-matplotlib)
  shadelab_install_missing || echo "bench: no matplotlib; the plot will be skipped" >&2
fi
mkdir -p bench/results
stamp=$(date +%Y%m%d-%H%M%S)
out=bench/results/bench-$stamp.json
build/bench/shadelab_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_min_time=0.05 --benchmark_out="$out" --benchmark_out_format=json "$@"
cp "$out" bench/results/latest.json
/usr/bin/python3 bench/summarize.py "$out" --plot bench/results/crossover.png --markdown bench/results/summary.md
