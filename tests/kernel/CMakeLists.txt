# Tests of the kernel-test harness itself.

# The guest has the devices vminit promises (vivid loopback nodes, vcan0, the gpio-sim chip and
# its teach_button line, working modprobe).
divsnav_add_kernel_test(NAME kernel_harness_devices
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/harness_devices_test.sh
  SETUP can,vivid,gpio TIMEOUT 60)

# A job's exit status comes back as vmrun's: 3 stays 3 (qemu itself always exits 0), and a
# job that cannot start gives 127, not 0. Runs vmrun on the host, so not through
# divsnav_add_kernel_test; same fixture and label.
add_test(NAME kernel_harness_exit_status
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/harness_exit_status_test.sh ${DIVSNAV_VMRUN} ${DIVSNAV_KERNEL_DIR})
set_tests_properties(kernel_harness_exit_status PROPERTIES
  LABELS kernel FIXTURES_REQUIRED divsnav_kernel TIMEOUT 120)
