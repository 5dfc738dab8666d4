# The daemon's parts.
add_executable(test_daemon test_daemon_paths.cpp)
target_link_libraries(test_daemon PRIVATE divsnav_daemon_paths divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(test_daemon_core test_fault_monitor.cpp test_command_loop.cpp
                                test_capture_thread.cpp test_parallel_worker.cpp test_doorbell.cpp)
target_include_directories(test_daemon_core PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_link_libraries(test_daemon_core PRIVATE divsnav_daemon_core divsnav_can_protocol
                                               divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon_core PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# divsd's configuration file: config/divsd.toml, the parser's errors (configs/), the printer.
add_executable(test_daemon_config test_daemon_config.cpp)
target_link_libraries(test_daemon_config PRIVATE divsnav_daemon_config divsnav_warnings
  GTest::gtest_main)
target_compile_definitions(test_daemon_config PRIVATE
  DIVSNAV_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/divsd.toml"
  DIVSNAV_BAD_CONFIGS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/configs")
gtest_discover_tests(test_daemon_config PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# The route store: route files and the routes directory (real files in a temporary directory).
add_executable(test_route_store test_route_file.cpp test_route_store.cpp)
target_link_libraries(test_route_store PRIVATE divsnav_route_store divsnav_warnings
                      divsnav_test_scratch_dir GTest::gtest_main)
gtest_discover_tests(test_route_store PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
target_compile_definitions(test_route_store PRIVATE
  DIVSNAV_ROUTE_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/route_file"
  DIVSNAV_LEGACY_ROUTE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/routes")

# The control socket: protocol, server, and divsctl against a server in the test process.
add_executable(test_control_protocol test_control_protocol.cpp)
target_link_libraries(test_control_protocol PRIVATE divsnav_daemon_control divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_control_protocol PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

find_package(Threads REQUIRED)
add_executable(test_control_server test_control_server.cpp)
target_link_libraries(test_control_server PRIVATE divsnav_daemon_control divsnav_warnings
                      divsnav_test_scratch_dir GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_control_server PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(test_divsctl test_divsctl.cpp)
target_link_libraries(test_divsctl PRIVATE divsnav_daemon_control divsnav_warnings
                      divsnav_test_scratch_dir GTest::gtest_main Threads::Threads)
target_compile_definitions(test_divsctl PRIVATE DIVSCTL="$<TARGET_FILE:divsctl>")
add_dependencies(test_divsctl divsctl)
gtest_discover_tests(test_divsctl PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

find_package(nlohmann_json 3 REQUIRED)

# divsd end to end, as a process, through divsctl (--sim; a few minutes of simulated robot).
add_executable(test_divsd_sim test_divsd_sim.cpp)
# (The binaries' paths are compiled in: gtest_discover_tests flattens list-valued properties
# such as ENVIRONMENT.)
# The flight log is read back by the independent reader (tests/log/check_flight_log.cjs on
# @mcap/core under Node.js, installed by tools/setup into BUILD/node).
find_program(DIVSNAV_NODE_PROGRAM NAMES node nodejs)
if(NOT DIVSNAV_NODE_PROGRAM)
  set(DIVSNAV_NODE_PROGRAM node)
endif()
target_compile_definitions(test_divsd_sim PRIVATE DIVSNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DIVSD_PATH="$<TARGET_FILE:divsd>" DIVSCTL_PATH="$<TARGET_FILE:divsctl>"
                           DIVSNAV_NODE="${DIVSNAV_NODE_PROGRAM}"
                           DIVSNAV_NODE_DIR="${CMAKE_BINARY_DIR}/node"
                           DIVSNAV_FLIGHT_LOG_CHECK="${PROJECT_SOURCE_DIR}/tests/log/check_flight_log.cjs")
target_link_libraries(test_divsd_sim PRIVATE divsnav_daemon_control divsnav_route_store divsnav_warnings
                                             nlohmann_json::nlohmann_json divsnav_test_scratch_dir
                                             GTest::gtest_main)
add_dependencies(test_divsd_sim divsd divsctl)
# Alone (RUN_SERIAL): their 100 ms safety deadlines are timed on a loaded machine otherwise.
gtest_discover_tests(test_divsd_sim PROPERTIES LABELS daemon TIMEOUT 600 RUN_SERIAL TRUE
                     DISCOVERY_TIMEOUT 60)

# The threaded daemon in-process over a whole simulated teach and replay: no allocation on its
# real-time threads (its own counting operator new).
add_executable(test_daemon_allocations test_daemon_allocations.cpp)
target_compile_definitions(test_daemon_allocations PRIVATE DIVSNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DIVSD_PATH="" DIVSCTL_PATH="$<TARGET_FILE:divsctl>")
target_include_directories(test_daemon_allocations PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_link_libraries(test_daemon_allocations PRIVATE divsnav_daemon_sim divsnav_warnings
                                                      divsnav_test_allocation_counter
                                                      divsnav_test_scratch_dir
                                                      nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(test_daemon_allocations divsctl)
gtest_discover_tests(test_daemon_allocations PROPERTIES LABELS daemon TIMEOUT 600 RUN_SERIAL TRUE
                     DISCOVERY_TIMEOUT 60)
include(${CMAKE_CURRENT_LIST_DIR}/guest.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/systemd.cmake)
