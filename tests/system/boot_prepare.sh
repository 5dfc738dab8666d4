#!/usr/bin/env bash
# tests/system/boot_prepare.sh BUILD_DIR BOOT_CHECK — the systemd boot test's preparation: runs
# in the qemu guest (vmrun --systemd), as root in the guest's root overlay, before systemd
# boots it. Installs divsnav the way README "On the robot" says, with a test configuration for
# the guest's devices (vivid, vcan0, gpio-sim), seeds the route the autostart replays, adds
# the test's units (divs-fwsim.service as the motor controller, divsnav-boot-test.service that
# runs `BOOT_CHECK run` and powers off with its status) and masks what a test guest does not
# need. Everything it writes is in the overlay, thrown away at power-off.
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 BUILD_DIR BOOT_CHECK" >&2; exit 2; }
build=$1
check=$2
job=${DIVSNAV_VMRUN_JOB:?not in a vmrun guest}
say() { echo "boot prepare [$(cut -d" " -f1 /proc/uptime) s]: $*"; }

# --- the README's install steps ------------------------------------------------------------
say "cmake --install $build --prefix /usr --strip"
cmake --install "$build" --prefix /usr --strip >/tmp/install.log || { cat /tmp/install.log; exit 1; }
systemd-sysusers
getent passwd divsd >/dev/null && getent group gpio >/dev/null || { say "sysusers failed"; exit 1; }
systemctl enable divsd.socket divsd.service 2>&1 | grep -v '^Created symlink' || true

# --- the robot: vivid's loopback as the camera, vcan0, gpio-sim's teach button --------------
say "the robot: vivid loopback, the route to replay"
camera=$("$check" vivid)
cat >/etc/divsd/divsd.toml <<CONF
# The boot test's robot (tests/system/boot_prepare.sh): vivid, vcan0, gpio-sim.
[divs]
downscale = 4
[control]
mode = "continuous"
[camera]
device = "$camera"
width = 640
height = 480
fps = 30
pixel_format = "GREY"
[can]
interface = "vcan0"
node_id = 1
heartbeat_timeout_ms = 1000
encoder_timeout_ms = 500
command_timeout_ms = 500
[button]
enabled = true
line = "teach_button"
active_low = true
debounce_ms = 20
long_press_ms = 3000
[loop]
realtime = true
[safety]
camera_stale_ms = 1500
odometry_stale_ms = 1000
low_confidence_time_s = 10.0
recovery = "auto"
[routes]
max_route_length_m = 20.0
[autostart]
enabled = true
route = "latest"
delay_s = 3.0
CONF
divsd --check-config /etc/divsd/divsd.toml
mkdir -p /var/lib/divsd/routes
"$check" route /etc/divsd/divsd.toml /var/lib/divsd/routes seed

# --- the test's units ------------------------------------------------------------------------
cat >/etc/systemd/system/divs-fwsim.service <<UNIT
[Unit]
Description=divsnav motor-controller firmware model on vcan0 (the robot's firmware, in the test)
Before=divsd.service

[Service]
ExecStart=/usr/bin/divs-fwsim --interface vcan0 --node 1
Restart=on-failure

[Install]
WantedBy=multi-user.target
UNIT
cat >/etc/systemd/system/divsnav-boot-test.service <<UNIT
[Unit]
Description=divsnav boot test (tests/system/boot_check run)
Wants=divs-fwsim.service
After=divs-fwsim.service systemd-udev-trigger.service
Before=divsd.service

[Service]
Type=simple
ExecStart=/bin/bash -c '. /run/divsnav-kernel.env; "$check" run; echo \$\$? >"$job/rc"; sync; systemctl poweroff --force --force'
StandardOutput=journal+console
StandardError=journal+console

[Install]
WantedBy=multi-user.target
UNIT
systemctl enable divs-fwsim.service divsnav-boot-test.service 2>&1 | grep -v '^Created symlink' || true

# --- a lean guest ------------------------------------------------------------------------------
# tmpfiles' "D /tmp" would empty /tmp at boot: the job dir (a 9p share) and build trees live there.
echo 'd /tmp 1777 root root -' >/etc/tmpfiles.d/tmp.conf
systemctl set-default multi-user.target >/dev/null 2>&1
systemctl mask getty.target dbus.service dbus.socket systemd-logind.service timers.target \
  remote-fs.target systemd-timesyncd.service systemd-pstore.service systemd-firstboot.service \
  systemd-random-seed.service systemd-machine-id-commit.service systemd-update-utmp.service \
  systemd-update-utmp-runlevel.service systemd-binfmt.service proc-sys-fs-binfmt_misc.automount \
  systemd-repart.service systemd-journal-flush.service systemd-remount-fs.service \
  systemd-user-sessions.service systemd-ask-password-wall.path systemd-ask-password-console.path \
  postgresql.service e2scrub_reap.service cron.service >/dev/null 2>&1
say "ready to boot"
