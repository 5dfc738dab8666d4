#!/usr/bin/env bash
# harness_devices_test.sh — run in the guest: the devices vminit promises are there.
set -u
fail=0
check() {  # check DESCRIPTION COMMAND...
  if "${@:2}" >/dev/null 2>&1; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi
}
# GIVEN a guest booted with --setup can,vivid,gpio
# THEN vivid's capture and output nodes exist and are vivid's
check "/dev/video0 is a character device" test -c /dev/video0
check "/dev/video1 is a character device" test -c /dev/video1
check "video0 is vivid" grep -q vivid /sys/class/video4linux/video0/name
check "video1 is vivid" grep -q vivid /sys/class/video4linux/video1/name
# AND vcan0 exists, is a CAN device (type 280) and is up
check "vcan0 exists" test -d /sys/class/net/vcan0
check "vcan0 is ARPHRD_CAN" grep -qx 280 /sys/class/net/vcan0/type
check "vcan0 is up" sh -c '[ $(( $(cat /sys/class/net/vcan0/flags) & 1 )) -eq 1 ]'
# AND the gpio-sim chip with its teach_button line, and the pull file a test drives
check "DIVSNAV_GPIOSIM_CHIP is a chardev" test -c "${DIVSNAV_GPIOSIM_CHIP:-/nonexistent}"
check "sim_gpio3/pull exists" test -f "${DIVSNAV_GPIOSIM_SYSFS:-/nonexistent}/sim_gpio3/pull"
check "line 3 is named teach_button" \
  grep -qx teach_button /sys/kernel/config/gpio-sim/divsnav/bank0/line3/name
# AND the job may reload modules (camera unplug tests reload vivid)
check "modprobe sees the guest's modules" modprobe -n vivid
check "vivid is loaded" grep -q '^vivid ' /proc/modules
# AND the job writes into its overlay, not into the host
check "root is writable (overlay)" sh -c 'echo x > /divsnav-overlay-probe'
exit $fail
