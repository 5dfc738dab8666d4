# The daemon's parts.
add_executable(test_daemon test_daemon_paths.cpp)
target_link_libraries(test_daemon PRIVATE divsnav_daemon_paths divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
