#!/usr/bin/env bash
# scripts/sanitize.sh [CTEST ARGS…]: the whole test suite built with AddressSanitizer and UBSan
# (-DSHADELAB_SANITIZE=ON) in build-asan/; any report fails the test it happens in. Built for
# the portable baseline, -march=x86-64-v2 (no AVX, no FMA), where ./test.sh builds for this CPU:
# CI so runs the whole suite at both levels.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
shadelab_install_missing
if [ ! -f build-asan/CMakeCache.txt ]; then
  # Without MPI: OpenMPI's own allocations at exit are leaks to LeakSanitizer (the MPI tests skip).
  cmake -S . -B build-asan -DSHADELAB_SANITIZE=ON -DSHADELAB_MPI=OFF -DSHADELAB_MARCH=x86-64-v2 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build build-asan -j"$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- |Built target|Consolidate compiler' || true
[ "${PIPESTATUS[0]}" -eq 0 ]
cd build-asan
# Embree and OpenImageIO keep allocations for the process's life: no leak reports at exit.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
./shadelab --version 2>/dev/null | sed 's/^/sanitize.sh: /' || true
exec ctest --output-on-failure -j"$(nproc)" --timeout 170 "$@"
