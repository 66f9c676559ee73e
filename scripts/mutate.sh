#!/usr/bin/env bash
# scripts/mutate.sh [PATTERN]: mutation testing. Each mutant in tests/mutants/mutants.txt (or
# those whose description matches PATTERN) is planted alone in a scratch copy of the tree, which
# is rebuilt and tested (the unit-test binary first, stopping at the first failure; then, if it
# passes, ctest, every test, stopping at the first that fails); a mutant the suite does not fail
# on "survived".
# Prints one line a mutant and the score; exits 1 if any survived, is stale (its expression no
# longer changes its file, or changes more than one line: mend the list as the code moves) or is
# invalid (it does not compile, so it tests nothing: a mutant must be a bug that builds). Slow (a rebuild and the suite a
# mutant): run it when a change touches the shading model, a core or the comparison, not in CI.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
pattern="${1:-}"
scratch="${SHADELAB_MUTATE_DIR:-/tmp/shadelab-mutate}"
mkdir -p "$scratch"
echo "mutate: copying the tree to $scratch/src-tree" >&2
rm -rf "$scratch/src-tree" && mkdir -p "$scratch/src-tree"
tar -C "$root" --exclude='./build*' --exclude='./.git' -cf - . | tar -C "$scratch/src-tree" -xf -
if [ ! -f "$scratch/build/CMakeCache.txt" ]; then
  cmake -S "$scratch/src-tree" -B "$scratch/build" -DCMAKE_BUILD_TYPE=Release -DSHADELAB_MARCH=native >/dev/null
fi
echo "mutate: building the unmutated tree" >&2
cmake --build "$scratch/build" -j"$(nproc)" >/dev/null
killed=0 survived=0 stale=0 invalid=0 total=0
while IFS='|' read -r file expr what; do
  trim() { sed 's/^ *//; s/ *$//' <<<"$1"; }
  file="$(trim "$file")" expr="$(trim "$expr")" what="$(trim "$what")"
  [ -z "$file" ] && continue
  case "$file" in \#*) continue ;; esac
  if [ -n "$pattern" ] && [[ "$what" != *"$pattern"* ]]; then continue; fi
  total=$((total + 1))
  target="$scratch/src-tree/$file"
  cp "$root/$file" "$target"
  sed -i -e "$expr" "$target"
  changed=$(diff "$root/$file" "$target" | grep -c '^<' || true)
  if [ "$changed" -eq 0 ]; then
    echo "STALE     $file: $what (the expression no longer matches)"
    stale=$((stale + 1))
    continue
  fi
  if [ "$changed" -ne 1 ]; then  # a mutant is one bug in one place
    echo "STALE     $file: $what (the expression changes $changed lines, not one)"
    stale=$((stale + 1))
    cp "$root/$file" "$target"
    continue
  fi
  # First the unit tests alone, in one process that stops at the first failure (~80 s for the
  # whole binary, against ~4 minutes for ctest's 550 processes); only a mutant they all pass
  # is built whole and put through every test ctest runs (the Python module's, the ISA runs).
  if ! cmake --build "$scratch/build" --target shadelab shadelab_tests -j"$(nproc)" >/dev/null 2>&1; then
    echo "INVALID   $file: $what (it does not compile: no test was run)"
    invalid=$((invalid + 1))
  elif ! (cd "$scratch/build" && timeout 900 tests/shadelab_tests --gtest_fail_fast --gtest_brief=1 >/dev/null 2>&1); then
    echo "killed    $file: $what"
    killed=$((killed + 1))
  elif ! cmake --build "$scratch/build" -j"$(nproc)" >/dev/null 2>&1; then
    echo "INVALID   $file: $what (it does not compile: no test was run)"
    invalid=$((invalid + 1))
  elif (cd "$scratch/build" && ctest -j"$(nproc)" --timeout 600 --stop-on-failure >/dev/null 2>&1); then
    echo "SURVIVED  $file: $what"
    survived=$((survived + 1))
  else
    echo "killed    $file: $what"
    killed=$((killed + 1))
  fi
  cp "$root/$file" "$target"
done < tests/mutants/mutants.txt
cmake --build "$scratch/build" -j"$(nproc)" >/dev/null  # the tree as it is, for the next run
echo "mutate: $killed of $total killed, $survived survived, $stale stale, $invalid invalid"
[ "$survived" -eq 0 ] && [ "$stale" -eq 0 ] && [ "$invalid" -eq 0 ]
