#!/usr/bin/env bash
# user_build_test.sh SOURCE_DIR WORK_DIR — a user's or a packager's plain build does not turn
# warnings into errors: `cmake -DCMAKE_BUILD_TYPE=Release` (no DIVSNAV_WERROR given) configures
# compile commands without -Werror. Warnings are errors in the project's own checks only
# (tools/setup and tools/check pass -DDIVSNAV_WERROR=ON, and build at -O3 where GCC's
# optimiser-only warnings appear), never in a build on a compiler the project has not seen.
set -u
src=$1 work=$2
rm -rf "$work"
# GIVEN a fresh build folder WHEN it is configured as a user would configure it
if ! cmake -S "$src" -B "$work" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$work.log" 2>&1; then
  cat "$work.log"
  echo "FAIL: cmake -DCMAKE_BUILD_TYPE=Release failed to configure"
  exit 1
fi
# THEN warnings stay warnings: no -Werror in any compile command, DIVSNAV_WERROR off
fail=0
if grep -q -- '-Werror' "$work/compile_commands.json"; then
  echo "FAIL: a plain Release build compiles with -Werror:"
  grep -m3 -o '"command": "[^"]*-Werror[^"]*' "$work/compile_commands.json" | cut -c1-200
  fail=1
fi
grep -qx 'DIVSNAV_WERROR:BOOL=OFF' "$work/CMakeCache.txt" ||
  { echo "FAIL: DIVSNAV_WERROR is not OFF by default: $(grep '^DIVSNAV_WERROR' "$work/CMakeCache.txt")"; fail=1; }
# AND the option exists and still works: the project's checks turn it on
grep -q -- '-Wall' "$work/compile_commands.json" || { echo "FAIL: no warnings at all"; fail=1; }
rm -rf "$work" "$work.log"
[[ $fail -eq 0 ]] && echo "PASS: a plain Release build keeps warnings as warnings"
exit $fail
