#!/usr/bin/env bash
# libfuzzer_coverage_test.sh SOURCE_DIR WORK_DIR — the coverage-guided mode builds and is not
# blind. A clang build with -DDIVSNAV_LIBFUZZER=ON (in WORK_DIR, kept between runs; ccache makes
# a rebuild quick) links the fuzz targets against libFuzzer; run over its seed corpus, each target
# must already see the branches of the library code it calls, not only its own file's.
#
# Edges libFuzzer reports over the seed corpus ("INITED cov:"), without ASan: odometry CSV 143,
# CAN frames 101 with every project library instrumented; 17 and 19 when only the target's own
# file was (the old DIVSNAV_LIBFUZZER). The bar sits between, with room for the parsers to change.
set -u
src=$1 work=$2
minimum=60
fail=0
command -v clang++ >/dev/null ||
  { echo "FAIL: clang++ not found (tools/debian-packages.txt: clang, libclang-rt-14-dev)"; exit 1; }
# GIVEN the fuzz targets built with clang and -DDIVSNAV_LIBFUZZER=ON
if [[ ! -f $work/build.ninja ]]; then
  rm -rf "$work"
  if ! cmake -S "$src" -B "$work" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
         -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDIVSNAV_LIBFUZZER=ON >"$work.log" 2>&1; then
    cat "$work.log"
    echo "FAIL: configuring the libFuzzer build failed"
    exit 1
  fi
fi
if ! cmake --build "$work" --target fuzz_odometry_csv fuzz_can_frames -- -j"$(nproc)" \
       >"$work.log" 2>&1; then
  tail -40 "$work.log"
  echo "FAIL: building the libFuzzer targets failed (log: $work.log)"
  exit 1
fi
scratch=$(mktemp -d "${TMPDIR:-/tmp}/divsnav-libfuzzer.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
# WHEN each runs its seed corpus once (-runs=0: no mutation, deterministic)
# THEN libFuzzer sees at least $minimum edges
check() {  # check NAME BINARY CORPUS
  local out cov
  out=$(cd "$scratch" && "$2" -runs=0 "$3" 2>&1)
  cov=$(sed -n 's/.*INITED cov: \([0-9]*\).*/\1/p' <<<"$out" | head -1)
  if [[ -z $cov ]]; then
    echo "$out" | tail -20
    echo "FAIL $1: libFuzzer reported no coverage"
    fail=1
  elif ((cov < minimum)); then
    echo "FAIL $1: libFuzzer sees $cov edges over the seed corpus (< $minimum): the libraries it" \
         "calls are not instrumented"
    fail=1
  else
    echo "ok   $1: $cov edges over the seed corpus"
  fi
}
check odometry_csv "$work/tests/fuzz/fuzz_odometry_csv" "$src/tests/fuzz/corpus/odometry_csv"
check can_frames "$work/tests/hardware/fuzz_can_frames" "$src/tests/hardware/corpus/can_frames"
exit $fail
