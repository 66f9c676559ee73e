#!/usr/bin/env bash
# ./test.sh [CTEST ARGS…]: the same set-up as run.sh, then the whole test suite through ctest.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup.sh
shadelab_install_missing
shadelab_build
# First, what the run covers: the -march= of the build and Embree's kernels on this CPU.
build/shadelab --version | sed 's/^/test.sh: /'
cd build
# Each test has its own timeout (tests/CMakeLists.txt); --timeout is for any that has none.
exec ctest --output-on-failure -j"$(nproc)" --timeout 170 "$@"
