# The daemon's parts.
add_executable(test_daemon test_daemon_paths.cpp)
target_link_libraries(test_daemon PRIVATE divsnav_daemon_paths divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(test_daemon_core test_fault_monitor.cpp test_command_loop.cpp)
target_include_directories(test_daemon_core PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_link_libraries(test_daemon_core PRIVATE divsnav_daemon_core divsnav_can_protocol
                                               divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon_core PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
