# CAN tests: host-only (protocol client against the firmware model, SocketCanBus
# logic on a socketpair) and, in the qemu guest against the real vcan driver, label "kernel".
add_executable(test_can_host
  ${CMAKE_CURRENT_LIST_DIR}/test_can_motor_controller_client.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_can_socketcan_bus.cpp)
target_link_libraries(test_can_host PRIVATE divsnav_hw_can divsnav_nav divsnav_common
  divsnav_firmware_model divsnav_can_protocol divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_can_host PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)

# Its own binary: it replaces the global operator new to count allocations.
add_executable(test_can_allocations ${CMAKE_CURRENT_LIST_DIR}/test_can_allocations.cpp)
target_link_libraries(test_can_allocations PRIVATE divsnav_hw_can divsnav_hw_drive_base divsnav_nav
                      divsnav_test_allocation_counter
  divsnav_firmware_model divsnav_can_protocol divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_can_allocations PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)

add_executable(test_can_vcan ${CMAKE_CURRENT_LIST_DIR}/test_can_vcan.cpp)
target_link_libraries(test_can_vcan PRIVATE divsnav_hw_can divsnav_nav divsnav_common
  divsnav_firmware_model divsnav_can_protocol divsnav_test_dbc divsnav_warnings GTest::gtest_main)
target_compile_definitions(test_can_vcan PRIVATE DIVSNAV_CAN_DBC_PATH="${DIVSNAV_CAN_DBC}"
  DIVS_FWSIM_PATH="$<TARGET_FILE:divs-fwsim>")
add_dependencies(test_can_vcan divs-fwsim)
if(COMMAND divsnav_add_kernel_test)
  divsnav_add_kernel_test(NAME can_vcan COMMAND $<TARGET_FILE:test_can_vcan> SETUP can
                          TIMEOUT 120)
endif()

# CAN payload fuzz target (tests/fuzz's driver; corpus in tests/hardware/corpus/can_frames).
if(COMMAND divsnav_add_fuzz_target)
  divsnav_add_fuzz_target(can_frames SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_can_frames.cpp
    LIBRARIES divsnav_hw_can divsnav_firmware_model divsnav_can_protocol)
endif()
