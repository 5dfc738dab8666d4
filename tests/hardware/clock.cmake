# hw::MonotonicClock (the simulated clock is tested with the simulated devices in tests/sim).
add_executable(test_hw_clock ${CMAKE_CURRENT_LIST_DIR}/test_monotonic_clock.cpp)
target_link_libraries(test_hw_clock PRIVATE divsnav_hw_clock divsnav_common divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_hw_clock PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)
