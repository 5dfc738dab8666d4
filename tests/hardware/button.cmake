# Teach-button tests: the debouncer on the host, the GPIO backend in the qemu guest on gpio-sim.
add_executable(test_debouncer ${CMAKE_CURRENT_LIST_DIR}/test_debouncer.cpp)
target_link_libraries(test_debouncer PRIVATE divsnav_hw_button divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_debouncer PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)

add_executable(test_gpio_button_sim ${CMAKE_CURRENT_LIST_DIR}/test_gpio_button_sim.cpp)
target_link_libraries(test_gpio_button_sim PRIVATE divsnav_hw_button divsnav_warnings
                      divsnav_test_allocation_counter
                      GTest::gtest_main)
if(COMMAND divsnav_add_kernel_test)
  divsnav_add_kernel_test(NAME button_gpio_sim COMMAND $<TARGET_FILE:test_gpio_button_sim>
                          SETUP gpio TIMEOUT 120)
endif()
