# The configuration library (issue 9): the TOML reader's errors and the writer's round trip.
add_executable(test_config test_config.cpp)
target_link_libraries(test_config PRIVATE divsnav_config divsnav_nav divsnav_core divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_config PROPERTIES LABELS config DISCOVERY_TIMEOUT 60)
