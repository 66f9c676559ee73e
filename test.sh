#!/usr/bin/env bash
# ./test.sh [CTEST ARGS…]: the same set-up as run.sh, then the whole test suite through ctest.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup.sh
shadelab_install_missing
shadelab_build
cd build
exec ctest --output-on-failure -j"$(nproc)" "$@"
