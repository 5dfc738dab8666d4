# The daemon's parts.
add_executable(test_daemon test_daemon_paths.cpp)
target_link_libraries(test_daemon PRIVATE divsnav_daemon_paths divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# The control socket: protocol, server, and divsctl against a server in the test process.
add_executable(test_control_protocol test_control_protocol.cpp)
target_link_libraries(test_control_protocol PRIVATE divsnav_daemon_control divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_control_protocol PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

find_package(Threads REQUIRED)
add_executable(test_control_server test_control_server.cpp)
target_link_libraries(test_control_server PRIVATE divsnav_daemon_control divsnav_warnings
                      GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_control_server PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(test_divsctl test_divsctl.cpp)
target_link_libraries(test_divsctl PRIVATE divsnav_daemon_control divsnav_warnings
                      GTest::gtest_main Threads::Threads)
target_compile_definitions(test_divsctl PRIVATE DIVSCTL="$<TARGET_FILE:divsctl>")
add_dependencies(test_divsctl divsctl)
gtest_discover_tests(test_divsctl PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
