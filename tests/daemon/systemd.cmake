# divsd as a systemd service (issue 12): the watchdog's progress decision and socket
# activation's handoff (unit tests), and divsd --sim with systemd's side faked (notify socket,
# watchdog, activated socket). The units themselves: tests/system.
add_executable(test_daemon_systemd ${CMAKE_CURRENT_LIST_DIR}/test_progress_watchdog.cpp)
target_link_libraries(test_daemon_systemd PRIVATE divsnav_daemon_systemd divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_daemon_systemd PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

if(TARGET divsd)
  add_executable(test_divsd_systemd ${CMAKE_CURRENT_LIST_DIR}/test_divsd_systemd.cpp)
  target_compile_definitions(test_divsd_systemd PRIVATE DIVSNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             DIVSD_PATH="$<TARGET_FILE:divsd>" DIVSCTL_PATH="$<TARGET_FILE:divsctl>")
  target_link_libraries(test_divsd_systemd PRIVATE divsnav_warnings nlohmann_json::nlohmann_json
                        divsnav_test_scratch_dir GTest::gtest_main)
  add_dependencies(test_divsd_systemd divsd divsctl)
  gtest_discover_tests(test_divsd_systemd PROPERTIES LABELS daemon TIMEOUT 120
                       DISCOVERY_TIMEOUT 60)
endif()
