# The MCAP writer and reader (divsnav_log): unit tests through the project's own reader, and an
# independent check of the files it writes by the npm package @mcap/core (with fzstd for the
# zstd chunks), installed by tools/setup into BUILD/node from tests/log/node/package-lock.json.
add_executable(test_log test_mcap.cpp)
target_link_libraries(test_log PRIVATE divsnav_log divsnav_warnings divsnav_test_scratch_dir
                      GTest::gtest_main)
gtest_discover_tests(test_log PROPERTIES LABELS log DISCOVERY_TIMEOUT 60)

# The flight recorder: its lock-free record queue, the JSON channels, the segment ring.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
find_package(nlohmann_json REQUIRED)
add_executable(test_flight_log test_flight_log.cpp)
target_link_libraries(test_flight_log PRIVATE divsnav_flight_log divsnav_warnings
                      divsnav_test_scratch_dir nlohmann_json::nlohmann_json PkgConfig::TURBOJPEG
                      GTest::gtest_main)
gtest_discover_tests(test_flight_log PROPERTIES LABELS log DISCOVERY_TIMEOUT 60)

# mcap_fixture_writer DIR: writes the files the independent reader checks, each with a
# FILE.expect.json saying what it holds.
find_package(nlohmann_json REQUIRED)
add_executable(mcap_fixture_writer mcap_fixture_writer.cpp)
target_link_libraries(mcap_fixture_writer PRIVATE divsnav_log divsnav_warnings
                      nlohmann_json::nlohmann_json)

# Node.js comes from Debian's nodejs package (tools/debian-packages.txt). Without it the test
# still exists and fails, saying so: it never skips.
find_program(DIVSNAV_NODE NAMES node nodejs)
if(NOT DIVSNAV_NODE)
  set(DIVSNAV_NODE node)
endif()
set(fixtures ${CMAKE_CURRENT_BINARY_DIR}/independent-reader)
add_test(NAME log_mcap_independent_reader
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/independent_reader_test.sh
          $<TARGET_FILE:mcap_fixture_writer> ${DIVSNAV_NODE}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_mcap.cjs ${CMAKE_BINARY_DIR}/node ${fixtures})
set_tests_properties(log_mcap_independent_reader PROPERTIES LABELS log TIMEOUT 120)
