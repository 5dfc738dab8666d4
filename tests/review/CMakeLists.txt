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
                      divsnav_test_scratch_dir nlohmann_json::nlohmann_json PkgConfig::TURBOJPEG
                      GTest::gtest_main)
target_compile_definitions(test_review_report PRIVATE
  DIVS_SIM="$<TARGET_FILE:divs-sim>" DIVS_REPORT="$<TARGET_FILE:divs-report>"
  SCENARIO="${PROJECT_SOURCE_DIR}/config/scenarios/corridor_demo.toml")
add_dependencies(test_review_report divs-sim divs-report)
gtest_discover_tests(test_review_report PROPERTIES LABELS review TIMEOUT 180
                     DISCOVERY_TIMEOUT 60)

# FlightLogData on logs written message by message (segments, modes, faults, loop timing).
add_executable(test_review_flight_log_data test_flight_log_data.cpp)
target_link_libraries(test_review_flight_log_data PRIVATE divsnav_review divsnav_log
                      divsnav_warnings divsnav_test_scratch_dir nlohmann_json::nlohmann_json
                      GTest::gtest_main)
gtest_discover_tests(test_review_flight_log_data PROPERTIES LABELS review DISCOVERY_TIMEOUT 60)

# Headless Chromium (Debian's chromium, driven by puppeteer-core from BUILD/node: tools/setup)
# opens the report of a divs-sim run: no failed request, no console error, every figure present
# and non-empty; the screenshot is kept beside it (report_browser/browser.png). Never skips:
# without Chromium or the npm packages it fails, saying so.
find_program(DIVSNAV_CHROMIUM NAMES chromium chromium-browser)
if(NOT DIVSNAV_CHROMIUM)
  set(DIVSNAV_CHROMIUM chromium)
endif()
find_program(DIVSNAV_NODE_FOR_REVIEW NAMES node nodejs)
if(NOT DIVSNAV_NODE_FOR_REVIEW)
  set(DIVSNAV_NODE_FOR_REVIEW node)
endif()
set(report_browser ${CMAKE_CURRENT_BINARY_DIR}/report_browser)
add_test(NAME review.report_opens_in_headless_chromium
  COMMAND sh -c "rm -rf \"$2\" && \"$0\" run \"$1\" --out \"$2/sim\" >/dev/null && \"$3\" \"$2/sim\" --out \"$2/report\" >/dev/null 2>&1 && \"$4\" \"$5\" \"$6\" \"$7\" \"$2/report/index.html\" \"$2/browser.png\" && test -s \"$2/browser.png\""
          $<TARGET_FILE:divs-sim> ${PROJECT_SOURCE_DIR}/config/scenarios/corridor_demo.toml
          ${report_browser} $<TARGET_FILE:divs-report> ${DIVSNAV_NODE_FOR_REVIEW}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_report_browser.cjs ${CMAKE_BINARY_DIR}/node
          ${DIVSNAV_CHROMIUM})
set_tests_properties(review.report_opens_in_headless_chromium PROPERTIES LABELS review
                     TIMEOUT 300)

# divs-report on a synthetic divsd log of the one-hour benchmark's shape, shortened
# (tools/divs-bench/synthetic_flight_log.h): counts, distances, route pairing and the strip.
add_executable(test_review_synthetic_report test_synthetic_report.cpp)
target_link_libraries(test_review_synthetic_report PRIVATE divsnav_synthetic_flight_log
                      divsnav_warnings divsnav_test_scratch_dir GTest::gtest_main)
target_compile_definitions(test_review_synthetic_report PRIVATE
  DIVS_REPORT="$<TARGET_FILE:divs-report>")
add_dependencies(test_review_synthetic_report divs-report)
gtest_discover_tests(test_review_synthetic_report PROPERTIES LABELS review TIMEOUT 300
                     DISCOVERY_TIMEOUT 60)
