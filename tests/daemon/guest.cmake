# divsd on the real kernel drivers, in the qemu guest (label "kernel"): vivid as the camera (the
# test feeds it the synthetic corridor at the robot's pose), divs-fwsim on vcan0 as the motor
# controller, gpio-sim's "teach_button" as the button. Teach, replay, camera unplug (vivid's
# Disconnect, then rmmod vivid and modprobe it again: the job runs as root in the guest), CAN
# silence.
add_executable(test_divsd_guest ${CMAKE_CURRENT_LIST_DIR}/test_divsd_guest.cpp
                                ${PROJECT_SOURCE_DIR}/tests/hardware/vivid_loopback.cpp
                                ${PROJECT_SOURCE_DIR}/tests/hardware/vivid_output.cpp)
target_include_directories(test_divsd_guest PRIVATE ${PROJECT_SOURCE_DIR}/tests/hardware)
target_compile_definitions(test_divsd_guest PRIVATE
  DIVSD_PATH="$<TARGET_FILE:divsd>" DIVSCTL_PATH="$<TARGET_FILE:divsctl>"
  DIVS_FWSIM_PATH="$<TARGET_FILE:divs-fwsim>")
target_link_libraries(test_divsd_guest PRIVATE divsnav_eval divsnav_can_protocol divsnav_warnings
                      nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(test_divsd_guest divsd divsctl divs-fwsim)
if(COMMAND divsnav_add_kernel_test)
  divsnav_add_kernel_test(NAME divsd_guest COMMAND $<TARGET_FILE:test_divsd_guest>
                          SETUP can,vivid,gpio TIMEOUT 420)
endif()
