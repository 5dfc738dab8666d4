#!/usr/bin/env bash
# harness_exit_status_test.sh VMRUN WORKDIR — vmrun returns the guest job's own exit status.
set -u
vmrun=$1 work=$2
fail=0
# GIVEN a guest job that exits 3, WHEN run through vmrun, THEN vmrun exits 3
# (AND the job sees the host's /tmp, where build trees of CI clones often live: exit 9 if not).
probe=$(mktemp "${TMPDIR:-/tmp}/divsnav-vmrun-probe.XXXXXX")
trap 'rm -f "$probe"' EXIT
"$vmrun" --workdir "$work" --setup "" --timeout 60 -- sh -c 'test -f "$1" || exit 9; exit 3' sh "$probe"
rc=$?
[[ $rc -eq 3 ]] || { echo "FAIL: exit 3 in the guest came back as $rc (9: host file not visible)"; fail=1; }
# GIVEN a command that does not exist, WHEN run through vmrun, THEN the status is 127 (not 0).
"$vmrun" --workdir "$work" --setup "" --timeout 60 -- /nonexistent/divsnav-no-such-program
rc=$?
[[ $rc -eq 127 ]] || { echo "FAIL: a missing program came back as $rc"; fail=1; }
# GIVEN a bad --setup item, WHEN vmrun starts, THEN it refuses with 125 before booting.
"$vmrun" --workdir "$work" --setup bogus -- true 2>/dev/null
rc=$?
[[ $rc -eq 125 ]] || { echo "FAIL: --setup bogus gave $rc"; fail=1; }
# GIVEN a guest that cannot boot (an initramfs without /init: the kernel panics)
# WHEN run through vmrun THEN it retries the boot and gives 125, never the job's status.
broken=$(mktemp -d "${TMPDIR:-/tmp}/divsnav-vmrun-broken.XXXXXX")
trap 'rm -f "$probe"; rm -rf "$broken"' EXIT
ln -s "$(readlink -f "$work/vmlinux")" "$broken/vmlinux"
echo "not an initramfs" | gzip >"$broken/initrd.gz"
out=$(VMRUN_BOOT_ATTEMPTS=2 "$vmrun" --workdir "$broken" --setup "" --timeout 60 -- true 2>&1)
rc=$?
[[ $rc -eq 125 ]] || { echo "FAIL: an unbootable guest gave $rc"; fail=1; }
[[ $out == *"attempt 2 of 2"* ]] || { echo "FAIL: no boot retries reported"; fail=1; }
[[ $fail -eq 0 ]] && echo "PASS: exit statuses propagate"
exit $fail
