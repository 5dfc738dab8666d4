# divsd on the robot (issue 12): its systemd units and what `cmake --install` puts around them.
#
# systemd_units (host, fast): the install into a DESTDIR root, `systemd-analyze verify` on the
# units, `systemd-analyze security --offline=yes` on the service at most 1.5 (systemd-timesyncd
# scores 2.3 and systemd-networkd 2.8 on Debian 12), sysusers.d.
add_test(NAME systemd_units
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/units_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/units 1.5)
set_tests_properties(systemd_units PROPERTIES LABELS systemd TIMEOUT 120)

# systemd_boot (label "system"): the qemu guest of the kernel tests boots systemd as PID 1 on
# the host's root with the project installed into its overlay (tests/kernel/vmrun --systemd,
# boot_prepare.sh), on vcan0 (divs-fwsim.service as the motor controller), vivid and gpio-sim,
# and boot_check.cpp checks the service: READY=1, the autostart at boot, the teach button,
# Restart=on-failure after SIGKILL, the watchdog, the socket's group, the stop.
find_package(nlohmann_json 3 REQUIRED)
if(TARGET divsd AND DEFINED DIVSNAV_VMRUN)
  add_executable(boot_check boot_check.cpp ${PROJECT_SOURCE_DIR}/tests/hardware/vivid_loopback.cpp
                            ${PROJECT_SOURCE_DIR}/tests/hardware/vivid_output.cpp)
  target_include_directories(boot_check PRIVATE ${PROJECT_SOURCE_DIR}/tests/daemon
                                                ${PROJECT_SOURCE_DIR}/tests/hardware)
  target_link_libraries(boot_check PRIVATE divsnav_eval divsnav_can_protocol divsnav_daemon_config
                        divsnav_route_store divsnav_nav divsnav_warnings
                        nlohmann_json::nlohmann_json)
  add_test(NAME systemd_boot
    COMMAND ${DIVSNAV_VMRUN} --workdir ${DIVSNAV_KERNEL_DIR} --setup can,vivid,gpio --timeout 600
            --systemd -- ${CMAKE_CURRENT_SOURCE_DIR}/boot_prepare.sh ${CMAKE_BINARY_DIR}
            $<TARGET_FILE:boot_check>)
  # Alone (RUN_SERIAL): 3-5 min of TCG that a second guest beside it slows enough to make
  # both miss their timing (seen: divsd_guest's divsd not answering within 60 s).
  set_tests_properties(systemd_boot PROPERTIES
    LABELS system FIXTURES_REQUIRED divsnav_kernel TIMEOUT 660 RUN_SERIAL TRUE)
endif()
