# The review report (divsnav_review, divs-report): the SVG plot writer's unit tests, and
# divs-report end to end on a divs-sim run with an initial offset (config/scenarios/
# corridor_demo.toml), checked against divs-sim's own metrics.json; bad input.
find_package(ZLIB REQUIRED)
add_executable(test_review_svg_plot test_svg_plot.cpp)
target_link_libraries(test_review_svg_plot PRIVATE divsnav_review divsnav_warnings ZLIB::ZLIB
                      GTest::gtest_main)
gtest_discover_tests(test_review_svg_plot PROPERTIES LABELS review DISCOVERY_TIMEOUT 60)

find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
find_package(nlohmann_json 3 REQUIRED)
add_executable(test_review_report test_report.cpp)
target_link_libraries(test_review_report PRIVATE divsnav_review divsnav_log divsnav_warnings
                      nlohmann_json::nlohmann_json PkgConfig::TURBOJPEG GTest::gtest_main)
target_compile_definitions(test_review_report PRIVATE
  DIVS_SIM="$<TARGET_FILE:divs-sim>" DIVS_REPORT="$<TARGET_FILE:divs-report>"
  SCENARIO="${PROJECT_SOURCE_DIR}/config/scenarios/corridor_demo.toml")
add_dependencies(test_review_report divs-sim divs-report)
gtest_discover_tests(test_review_report PROPERTIES LABELS review TIMEOUT 180
                     DISCOVERY_TIMEOUT 60)

# FlightLogData on logs written message by message (segments, modes, faults, loop timing).
add_executable(test_review_flight_log_data test_flight_log_data.cpp)
target_link_libraries(test_review_flight_log_data PRIVATE divsnav_review divsnav_log
                      divsnav_warnings nlohmann_json::nlohmann_json GTest::gtest_main)
gtest_discover_tests(test_review_flight_log_data PROPERTIES LABELS review DISCOVERY_TIMEOUT 60)
