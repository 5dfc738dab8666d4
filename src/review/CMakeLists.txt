# The review report of a flight log (divs-report): the log loaded into plain series
# (FlightLogData), a small SVG plot writer (SvgPlot; heat maps as inline PNG, zlib), and the
# self-contained HTML page.
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
add_library(divsnav_review STATIC flight_log_data.cpp svg_plot.cpp report_html.cpp)
target_include_directories(divsnav_review PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_review PUBLIC divsnav_log divsnav_flight_log
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB divsnav_warnings)
