# Sourced by run.sh and test.sh: installs the Debian packages that are missing, then configures
# and builds into build/. Idempotent; quick when everything is already there.

SHADELAB_PACKAGES=(
  build-essential cmake pkg-config
  libembree-dev libopenimageio-dev libopenexr-dev libglm-dev libassimp-dev libtomlplusplus-dev
  libcli11-dev libfmt-dev zlib1g-dev libpng-dev libjpeg62-turbo-dev nlohmann-json3-dev
  libopenmpi-dev openmpi-bin libgtest-dev libbenchmark-dev libosmesa6-dev python3-matplotlib
  pybind11-dev python3-dev python3-numpy python3-pytest
)

# The sanitizer and fuzz runs (.ci/run) also need clang, its sanitizer runtimes and libFuzzer;
# CI's layout check (scripts/function_lengths.py) Universal Ctags.
SHADELAB_FUZZ_PACKAGES=(clang libclang-rt-14-dev universal-ctags)

# shadelab_install_missing [PACKAGE…]: the packages named (default: SHADELAB_PACKAGES).
shadelab_install_missing() {
  local wanted=("$@")
  [ ${#wanted[@]} -eq 0 ] && wanted=("${SHADELAB_PACKAGES[@]}")
  local missing=()
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${#missing[@]} Debian packages (on a fresh machine a few minutes): ${missing[*]}" >&2
  local sudo="" start=$SECONDS
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; return 1; }
    sudo=sudo
  fi
  echo "setup: apt-get update" >&2
  $sudo apt-get update -qq
  echo "setup: apt-get install" >&2
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "setup: packages installed in $((SECONDS - start)) s" >&2
}

# shadelab_build: configures (once) and builds into build/, saying what it compiles — one line a
# file, or one line rewritten on a terminal — and nothing when everything is up to date.
shadelab_build() {
  if [ ! -f build/CMakeCache.txt ]; then
    echo "setup: configuring build/ (the first build takes ~4 minutes on 2 cores)" >&2
    # SHADELAB_WERROR=1 (CI's): a warning fails the build. The program is built for this
    # machine's CPU (AVX-512 where it has it); CMake's own default is a portable x86-64-v2.
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSHADELAB_MARCH=native \
      ${SHADELAB_WERROR:+-DSHADELAB_WERROR=ON} >/dev/null
  fi
  local tty=0
  [ -t 2 ] && tty=1
  cmake --build build -j"$(nproc)" 2>&1 | while IFS= read -r line; do
    if [[ $line =~ ^\[\ *([0-9]+)%\]\ Building\ CXX\ object\ .*/(src|tests|bench)/(.*)\.o$ ]]; then
      if [ $tty -eq 1 ]; then
        printf '\rsetup: building %3s%% %-60s' "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}/${BASH_REMATCH[3]}" >&2
      else
        echo "setup: building ${BASH_REMATCH[1]}% ${BASH_REMATCH[2]}/${BASH_REMATCH[3]}" >&2
      fi
    elif ! [[ $line =~ ^\[\ *[0-9]+%\]|^--\ |Built\ target|Consolidate\ compiler ]]; then
      printf '%s\n' "$line"
    fi
  done
  local status=${PIPESTATUS[0]}
  [ $tty -eq 1 ] && printf '\r%-80s\r' '' >&2
  return "$status"
}
