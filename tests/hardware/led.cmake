# Status LED tests: the blink pattern on the host, the GPIO output in the qemu guest on gpio-sim.
add_executable(test_led_pattern ${CMAKE_CURRENT_LIST_DIR}/test_led_pattern.cpp)
target_link_libraries(test_led_pattern PRIVATE divsnav_hw_led_pattern divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_led_pattern PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)

add_executable(test_status_led_sim ${CMAKE_CURRENT_LIST_DIR}/test_status_led_sim.cpp)
target_link_libraries(test_status_led_sim PRIVATE divsnav_hw_status_led divsnav_hw_button
                      divsnav_warnings divsnav_test_allocation_counter GTest::gtest_main)
if(COMMAND divsnav_add_kernel_test)
  divsnav_add_kernel_test(NAME status_led_gpio_sim COMMAND $<TARGET_FILE:test_status_led_sim>
                          SETUP gpio TIMEOUT 120)
endif()
