# Kernel-driver tests: test programs that run inside a throw-away qemu guest booted with Debian's
# kernel and the real vcan, vivid and gpio-sim drivers (tests/kernel/vmrun, tests/kernel/vminit).
#
#   divsnav_add_kernel_test(NAME <name> COMMAND <cmd> [args...]
#                           [SETUP <can,vivid,gpio>] [TIMEOUT <seconds>])
#
# registers the ctest test <name> (label "kernel") that runs <cmd> in a guest with the listed
# devices (default: all three) and passes or fails with <cmd>'s exit status; 125 means the VM
# itself failed. TIMEOUT (default 120) bounds the whole VM run, boot included (~4-5 s under
# TCG, more when the program loads big shared libraries over 9p). Every kernel test depends on
# the fixture test "kernel_setup", which runs tests/kernel/setup once per ctest run: it installs
# what the harness needs and prepares the guest in ${CMAKE_BINARY_DIR}/kernel (quick when done).
# Kernel tests are never skipped: the harness brings the drivers.
include_guard(GLOBAL)

set(DIVSNAV_KERNEL_DIR ${CMAKE_BINARY_DIR}/kernel CACHE PATH
    "Work dir of the kernel-test guest (kernel, modules, initramfs); made by tests/kernel/setup")
set(DIVSNAV_VMRUN ${CMAKE_CURRENT_LIST_DIR}/vmrun)

add_test(NAME kernel_setup COMMAND ${CMAKE_CURRENT_LIST_DIR}/setup ${DIVSNAV_KERNEL_DIR})
set_tests_properties(kernel_setup PROPERTIES
  FIXTURES_SETUP divsnav_kernel
  LABELS kernel
  # first run: apt packages, the kernel .deb and linux-source download, gpio-sim build
  TIMEOUT 1800)

function(divsnav_add_kernel_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;SETUP;TIMEOUT" "COMMAND")
  if(NOT arg_NAME OR NOT arg_COMMAND)
    message(FATAL_ERROR "divsnav_add_kernel_test: NAME and COMMAND are required")
  endif()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "divsnav_add_kernel_test(${arg_NAME}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT DEFINED arg_SETUP)
    set(arg_SETUP can,vivid,gpio)
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 120)
  endif()
  add_test(NAME ${arg_NAME}
           COMMAND ${DIVSNAV_VMRUN} --workdir ${DIVSNAV_KERNEL_DIR} --setup "${arg_SETUP}"
                   --timeout ${arg_TIMEOUT} -- ${arg_COMMAND})
  # vmrun stops the VM at TIMEOUT and says so; ctest's own limit is only a backstop.
  math(EXPR ctest_timeout "${arg_TIMEOUT} + 30")
  set_tests_properties(${arg_NAME} PROPERTIES
    LABELS kernel
    FIXTURES_REQUIRED divsnav_kernel
    TIMEOUT ${ctest_timeout})
endfunction()
