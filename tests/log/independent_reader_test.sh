#!/bin/sh
# independent_reader_test.sh FIXTURE_WRITER NODE CHECK_SCRIPT NODE_DIR OUT_DIR — writes the
# fixture files with the project's writer, then has the independent reader (@mcap/core, run by
# Node.js from NODE_DIR/node_modules, which tools/setup installs) check each of them. Fails,
# never skips, when Node.js or the npm packages are missing.
set -u
writer=$1 node=$2 script=$3 node_dir=$4 out=$5
if ! command -v "$node" >/dev/null 2>&1; then
  echo "FAIL: Node.js ($node) is not installed: run tools/setup (Debian package nodejs)" >&2
  exit 1
fi
if [ ! -d "$node_dir/node_modules/@mcap/core" ] || [ ! -d "$node_dir/node_modules/fzstd" ]; then
  echo "FAIL: $node_dir/node_modules lacks @mcap/core or fzstd: run tools/setup" >&2
  exit 1
fi
rm -rf "$out"
mkdir -p "$out" || exit 1
"$writer" "$out" || exit 1
fail=0
for file in zstd none empty merged; do
  "$node" "$script" "$node_dir" "$out/$file.mcap" "$out/$file.mcap.expect.json" || fail=1
done
exit $fail
