#!/usr/bin/env bash
# debian_packages_test.sh PACKAGE_LIST — every program the tools and the tests call comes from a
# package that a brand-new Debian 12 root (debootstrap --variant=minbase: the packages of
# priority "required") already has, or from one that PACKAGE_LIST (tools/debian-packages.txt,
# what tools/setup installs) names.
#
# The programs are listed by hand below: when a test, a tool or the kernel-test harness starts
# calling another program, add it here. Programs a kernel-test job calls inside the qemu guest
# count too: the job runs chrooted in the host's root (tests/kernel/vminit), so they come from
# the host's packages; only the guest's own /init runs on the initramfs's busybox.
set -u
list=$1
fail=0

# tools/setup, tools/check, tools/demo
programs=(bash dpkg-query apt-get sed grep awk id nproc cmake ctest ninja ccache c++ cc)
# tests: ctest commands (sh -c …), std::system() calls, the style gates
programs+=(sh cat wc test xargs git clang-format clang-tidy)
programs+=(ip)           # tests/hardware/test_can_vcan.cpp: ip link del/add dev vcan0
programs+=(modprobe rmmod) # tests/hardware/vivid_loopback.cpp, tests/kernel/harness_devices_test.sh
# tests/kernel: setup, vmrun, harness_exit_status_test.sh
programs+=(apt-cache dpkg dpkg-deb depmod flock od sha256sum xz tar cpio gzip make gcc find sort
           du head tail cut mktemp timeout busybox qemu-system-x86_64)
# tests/system: units_test.sh on the host; boot_prepare.sh and boot_check in the guest
programs+=(systemd-analyze systemd-sysusers systemctl journalctl setpriv)
programs+=(clang clang++)  # tests/fuzz/libfuzzer_coverage_test.sh
programs+=(node)  # tests/log/independent_reader_test.sh (npm: tools/setup installs it when missing)
programs+=(chromium)  # tests/review: the report in headless Chromium (puppeteer-core drives it)
files=(/usr/share/qemu/qboot.rom /usr/include/stdio.h)  # vmrun's -bios; libc6-dev for the modules
files+=(/lib/systemd/systemd /lib/systemd/systemd-udevd)  # the boot test's PID 1 and its udev
# libFuzzer's runtime, which clang links for -fsanitize=fuzzer
files+=("$(clang -print-resource-dir 2>/dev/null)/lib/linux/libclang_rt.fuzzer-x86_64.a")

mapfile -t listed < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$')
# What installing the list brings: its packages and their direct dependencies (apt installs
# those with them: g++ brings gcc-12 and g++-12, which own cc and c++). One dpkg-query call.
declare -A brought=()
for pkg in "${listed[@]}"; do brought[$pkg]="listed"; done
while IFS=$'\t' read -r pkg deps; do
  while read -r dep; do
    [[ -n $dep && -z ${brought[$dep]:-} ]] && brought[$dep]="pulled in by $pkg"
  done < <(tr ',|' '\n\n' <<<"$deps" | sed -e 's/(.*)//' -e 's/:.*//' -e 's/[[:space:]]//g')
done < <(dpkg-query -W -f='${Package}\t${Depends}, ${Pre-Depends}\n' "${listed[@]}" 2>/dev/null)

# Each program's and file's path, and the paths dpkg may have it under (usr-merged roots
# register /bin, /sbin, /lib; alternatives and diversions resolved by readlink).
declare -A path_of=()
whats=()
for program in "${programs[@]}"; do
  path=$(type -P "$program")
  if [[ -z $path ]]; then
    echo "FAIL $program is not installed: add its package to $list"
    fail=1
    continue
  fi
  path_of[$program]=$path
  whats+=("$program")
done
for file in "${files[@]}"; do
  if [[ ! -e $file ]]; then
    echo "FAIL $file is missing: add its package to $list"
    fail=1
    continue
  fi
  path_of[$file]=$file
  whats+=("$file")
done
candidates() {  # candidates PATH: the names dpkg may know PATH by, best first
  local real
  real=$(readlink -f "$1")
  printf '%s\n' "$1" "${1#/usr}" "$real" "${real#/usr}"
}
mapfile -t all < <(for what in "${whats[@]}"; do candidates "${path_of[$what]}"; done | sort -u)
# One dpkg -S call for every name: "package[, package…]: path" lines (diversions skipped).
declare -A owner_of=()
while read -r line; do
  [[ $line =~ ^([^\ ]+)(,\ [^:]*)?:\ (/.*)$ ]] || continue
  owner_of[${BASH_REMATCH[3]}]=${BASH_REMATCH[1]%%:*}
done < <(dpkg -S "${all[@]}" 2>/dev/null)
declare -A priority_of=()
while read -r pkg priority; do
  priority_of[$pkg]=$priority
done < <(dpkg-query -W -f='${Package} ${Priority}\n' "${owner_of[@]}" 2>/dev/null)

for what in "${whats[@]}"; do
  pkg=
  while read -r candidate; do
    pkg=${owner_of[$candidate]:-}
    [[ -n $pkg ]] && break
  done < <(candidates "${path_of[$what]}")
  if [[ -z $pkg ]]; then
    echo "FAIL $what (${path_of[$what]}) belongs to no Debian package"
    fail=1
  elif [[ -n ${brought[$pkg]:-} ]]; then
    echo "ok   $what: $pkg (${brought[$pkg]})"
  elif [[ ${priority_of[$pkg]:-} == required ]]; then
    echo "ok   $what: $pkg (priority required: in every Debian root)"
  else
    echo "FAIL $what comes from $pkg (priority ${priority_of[$pkg]:-unknown}): add $pkg to $list"
    fail=1
  fi
done
exit $fail
