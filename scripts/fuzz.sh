#!/usr/bin/env bash
# scripts/fuzz.sh [SECONDS]: builds the libFuzzer targets (clang, ASan + UBSan) into build-fuzz/
# and runs each for SECONDS (default 60) from its seed corpus in tests/fuzz/corpus/. Fails on a
# crash, a sanitizer report, a leak, a timeout (30 s an input) or an out-of-memory (3 GiB); the
# input that did it is left in build-fuzz/artifacts/. New inputs go to build-fuzz/corpus/, never
# into the repository.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
source scripts/setup.sh
shadelab_install_missing
shadelab_install_missing "${SHADELAB_FUZZ_PACKAGES[@]}"
if [ ! -f build-fuzz/CMakeCache.txt ]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSHADELAB_FUZZ=ON -DSHADELAB_MARCH=native -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    >/dev/null
fi
cmake --build build-fuzz -j"$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- |Built target' || true
[ "${PIPESTATUS[0]}" -eq 0 ]
mkdir -p build-fuzz/artifacts
status=0
for target in scene off obj import wire texture pattern reference; do
  corpus="build-fuzz/corpus/$target"
  mkdir -p "$corpus"
  echo "fuzz: $target for ${seconds} s"
  if ! ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0" \
      "build-fuzz/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=30 \
      -rss_limit_mb=3072 -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$target-" \
      "$corpus" "tests/fuzz/corpus/$target" >"build-fuzz/$target.log" 2>&1; then
    echo "fuzz: $target FAILED (build-fuzz/$target.log):"
    grep -E 'ERROR|SUMMARY|fuzz:|Test unit written' "build-fuzz/$target.log" | head -20
    status=1
  else
    grep -E '^stat::number_of_executed_units|^stat::new_units_added' "build-fuzz/$target.log" |
      tr '\n' ' '
    echo
  fi
done
exit $status
