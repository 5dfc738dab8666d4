# The common services: the clock and unit constants, atomic files.
add_executable(test_common test_clock.cpp test_atomic_file.cpp)
target_link_libraries(test_common PRIVATE divsnav_common divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_common PROPERTIES LABELS common DISCOVERY_TIMEOUT 60)
