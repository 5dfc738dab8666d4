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
programs+=(clang clang++)  # tests/fuzz/libfuzzer_coverage_test.sh
files=(/usr/share/qemu/qboot.rom /usr/include/stdio.h)  # vmrun's -bios; libc6-dev for the modules
# libFuzzer's runtime, which clang links for -fsanitize=fuzzer
files+=("$(clang -print-resource-dir 2>/dev/null)/lib/linux/libclang_rt.fuzzer-x86_64.a")

mapfile -t listed < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$')
# What installing the list brings: its packages and their direct dependencies (apt installs
# those with them: g++ brings gcc-12 and g++-12, which own cc and c++).
declare -A brought=()
for pkg in "${listed[@]}"; do
  brought[$pkg]="listed"
  while read -r dep; do
    [[ -n $dep && -z ${brought[$dep]:-} ]] && brought[$dep]="pulled in by $pkg"
  done < <(dpkg-query -W -f='${Depends}, ${Pre-Depends}' "$pkg" 2>/dev/null |
           tr ',|' '\n\n' | sed -e 's/(.*)//' -e 's/:.*//' -e 's/[[:space:]]//g')
done
# owner PATH: the package that ships PATH (usr-merged roots register /bin, /sbin, /lib paths;
# alternatives and diversions resolved).
owner() {
  local real candidate pkg
  real=$(readlink -f "$1")
  for candidate in "$1" "${1#/usr}" "$real" "${real#/usr}"; do
    pkg=$(dpkg -S "$candidate" 2>/dev/null | grep -v '^diversion by' | head -1 | cut -d: -f1)
    if [[ -n $pkg ]]; then
      echo "$pkg"
      return
    fi
  done
}
check() {  # check WHAT PATH
  local pkg priority
  pkg=$(owner "$2")
  if [[ -z $pkg ]]; then
    echo "FAIL $1 ($2) belongs to no Debian package"
    fail=1
    return
  fi
  priority=$(dpkg-query -W -f='${Priority}' "$pkg" 2>/dev/null)
  if [[ -n ${brought[$pkg]:-} ]]; then
    echo "ok   $1: $pkg (${brought[$pkg]})"
  elif [[ $priority == required ]]; then
    echo "ok   $1: $pkg (priority required: in every Debian root)"
  else
    echo "FAIL $1 comes from $pkg (priority $priority): add $pkg to $list"
    fail=1
  fi
}
for program in "${programs[@]}"; do
  path=$(type -P "$program")
  if [[ -z $path ]]; then
    echo "FAIL $program is not installed: add its package to $list"
    fail=1
    continue
  fi
  check "$program" "$path"
done
for file in "${files[@]}"; do
  if [[ ! -e $file ]]; then
    echo "FAIL $file is missing: add its package to $list"
    fail=1
    continue
  fi
  check "$file" "$file"
done
exit $fail
