# Sourced by run.sh and test.sh: installs the Debian packages that are missing, then configures
# and builds into build/. Idempotent; quick when everything is already there.

SHADELAB_PACKAGES=(
  build-essential cmake pkg-config
  libembree-dev libopenimageio-dev libglm-dev libassimp-dev libtomlplusplus-dev
  libcli11-dev libfmt-dev libgtest-dev libbenchmark-dev libosmesa6-dev python3-matplotlib
)

# The sanitizer and fuzz runs (.ci/run) also need clang, its sanitizer runtimes and libFuzzer.
SHADELAB_FUZZ_PACKAGES=(clang libclang-rt-14-dev)

# shadelab_install_missing [PACKAGE…]: the packages named (default: SHADELAB_PACKAGES).
shadelab_install_missing() {
  local wanted=("$@")
  [ ${#wanted[@]} -eq 0 ] && wanted=("${SHADELAB_PACKAGES[@]}")
  local missing=()
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; return 1; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

shadelab_build() {
  if [ ! -f build/CMakeCache.txt ]; then
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  cmake --build build -j"$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^-- |Built target|Consolidate compiler' || true
  [ "${PIPESTATUS[0]}" -eq 0 ]
}
