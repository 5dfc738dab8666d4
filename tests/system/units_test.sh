#!/usr/bin/env bash
# tests/system/units_test.sh BUILD_DIR WORK_DIR MAX_EXPOSURE — divsd's systemd units as
# `cmake --install BUILD_DIR --prefix /usr` installs them (into WORK_DIR/root, DESTDIR), checked
# on the host: every file in its place, the configuration kept on a reinstall, the sysusers.d
# entry creating its user and groups, `systemd-analyze verify` on both units, and
# `systemd-analyze security --offline=yes` on the service at most MAX_EXPOSURE (printed: the
# score the README records).
set -u
[[ $# -eq 3 ]] || { echo "usage: $0 BUILD_DIR WORK_DIR MAX_EXPOSURE" >&2; exit 2; }
build=$1
work=$2
max=$3
fail=0
check() {  # check WHAT COMMAND...: PASS/FAIL line
  local what=$1
  shift
  if "$@"; then echo "PASS $what"; else echo "FAIL $what"; fail=1; fi
}
rm -rf "$work"
mkdir -p "$work"
root=$work/root
if ! DESTDIR=$root cmake --install "$build" --prefix /usr >"$work/install.log" 2>&1; then
  cat "$work/install.log"
  echo "FAIL cmake --install $build (build every target first: tools/setup)"
  exit 1
fi
units=$root/usr/lib/systemd/system
for f in "$units/divsd.service" "$units/divsd.socket" "$root/usr/sbin/divsd" "$root/usr/bin/divsctl" \
         "$root/usr/lib/sysusers.d/divsd.conf" "$root/usr/lib/udev/rules.d/60-divsd-gpio.rules" \
         "$root/usr/lib/modules-load.d/divsd.conf" \
         "$root/usr/share/doc/divsnav/examples/80-can0.network" "$root/etc/divsd/divsd.toml"; do
  check "installed ${f#"$root"}" test -f "$f"
done
check "ExecStart names the installed divsd" grep -qx 'ExecStart=/usr/sbin/divsd' "$units/divsd.service"
check "/etc/divsd/divsd.toml is config/divsd.toml, valid" \
  "$root/usr/sbin/divsd" --check-config "$root/etc/divsd/divsd.toml"
echo '# edited on the robot' >>"$root/etc/divsd/divsd.toml"
DESTDIR=$root cmake --install "$build" --prefix /usr >"$work/install2.log" 2>&1
check "a reinstall keeps the robot's configuration" grep -q '^# edited on the robot' \
  "$root/etc/divsd/divsd.toml"

# sysusers.d: the user, its groups, its memberships (in the DESTDIR root's own passwd/group).
mkdir -p "$root/etc"
: >"$root/etc/passwd"
: >"$root/etc/group"
systemd-sysusers --root="$root" "$root/usr/lib/sysusers.d/divsd.conf" >"$work/sysusers.log" 2>&1
check "sysusers.d makes user divsd" grep -q '^divsd:x:[0-9]*:[0-9]*:divsnav navigation daemon:/var/lib/divsd:' "$root/etc/passwd"
check "sysusers.d: divsd in video and gpio" \
  sh -c "grep -q '^video:x:[0-9]*:divsd\$' '$root/etc/group' && grep -q '^gpio:x:[0-9]*:divsd\$' '$root/etc/group' && grep -q '^divsd:x:' '$root/etc/group'"

# systemd-analyze verify wants ExecStart='s binary on this machine: the same unit, pointed at
# the DESTDIR's divsd (nothing else changes).
mkdir -p "$work/verify"
sed "s|^ExecStart=/usr/sbin/divsd|ExecStart=$root/usr/sbin/divsd|" "$units/divsd.service" \
  >"$work/verify/divsd.service"
cp "$units/divsd.socket" "$work/verify/"
# --man=no: a minimal Debian has no man(1); verify would fail on Documentation=man:… there.
if systemd-analyze verify --man=no "$work/verify/divsd.service" "$work/verify/divsd.socket" \
     >"$work/verify.log" 2>&1 && [[ ! -s $work/verify.log ]]; then
  echo "PASS systemd-analyze verify divsd.service divsd.socket"
else
  cat "$work/verify.log"
  echo "FAIL systemd-analyze verify divsd.service divsd.socket"
  fail=1
fi
systemd-analyze security --offline=yes --no-pager "$work/verify/divsd.service" >"$work/security.log" 2>&1
score=$(sed -n 's/.*Overall exposure level for divsd.service: \([0-9.]*\).*/\1/p' "$work/security.log")
if [[ -n $score ]] && awk -v s="$score" -v m="$max" 'BEGIN { exit !(s <= m) }'; then
  echo "PASS systemd-analyze security --offline=yes divsd.service: $score (at most $max)"
else
  grep '✗' "$work/security.log"
  echo "FAIL systemd-analyze security --offline=yes divsd.service: '${score}', above $max"
  fail=1
fi
grep '✗' "$work/security.log" | sed 's/^/  exposed: /'
exit $fail
