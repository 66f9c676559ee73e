#!/usr/bin/env bash
# The quick benchmark suite (./run.sh bench): Google Benchmark JSON into out/bench/ (ignored by
# git), then the summary of ratios, the crossover and the fitted exponents, and the plot, there
# too. The committed summary (bench/results/) changes only when a run is copied in on purpose:
#   cp out/bench/summary.md out/bench/crossover.png bench/results/
#   bench/run_bench.sh [Google Benchmark flags…]
set -euo pipefail
cd "$(dirname "$0")/.."
if ! /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  source scripts/setup.sh
  SHADELAB_PACKAGES=(python3-matplotlib)
  shadelab_install_missing || echo "bench: no matplotlib; the plot will be skipped" >&2
fi
results=out/bench
mkdir -p "$results"
stamp=$(date +%Y%m%d-%H%M%S)
out=$results/bench-$stamp
common=(--benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_min_time=0.05
        --benchmark_out_format=json)
# The targets' ratios from repetitions interleaved at random (a shared machine's slow spells then
# fall on both sides of a ratio); everything else — the sphere sweep, build, prepare — in order,
# so that each scene is prepared once.
targets='^(render|floor|llvmpipe)/(teapot|bunny|sphere16128)/[^/]*/?1920x1080'
build/bench/shadelab_bench "${common[@]}" --benchmark_enable_random_interleaving=true \
  --benchmark_filter="$targets" --benchmark_out="$out-targets.json" "$@"
build/bench/shadelab_bench "${common[@]}" --benchmark_filter="-$targets" \
  --benchmark_out="$out-rest.json" "$@"
cp "$out-targets.json" "$results/latest-targets.json"
cp "$out-rest.json" "$results/latest-rest.json"
/usr/bin/python3 bench/summarize.py "$out-targets.json" "$out-rest.json" \
  --plot "$results/crossover.png" --markdown "$results/summary.md"
echo "bench: $results/summary.md and $results/crossover.png (copy them to bench/results/ to publish)"
