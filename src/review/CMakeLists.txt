# The review report of a flight log (divs-report): the log loaded into plain series
# (FlightLogData), a small SVG plot writer (SvgPlot; heat maps as inline PNG, zlib), the
# figures divs-sim shares (figures.h), and the self-contained HTML page.
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
add_library(divsnav_review STATIC flight_log_data.cpp svg_plot.cpp figures.cpp report_html.cpp)
target_include_directories(divsnav_review PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_review PUBLIC divsnav_log divsnav_flight_log
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB divsnav_warnings)

# divs-sim's output folder (metrics.json, path.csv, estimates.csv, the SVG figures) from the
# closed loop's results: the review library's figures on the simulator's types.
add_library(divsnav_review_sim STATIC sim_outputs.cpp)
target_include_directories(divsnav_review_sim PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_review_sim PUBLIC divsnav_review divsnav_sim_robot
  PRIVATE divsnav_common nlohmann_json::nlohmann_json divsnav_warnings)
