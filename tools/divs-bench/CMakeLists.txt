find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(divs-bench main.cpp camera_frames.cpp floor_pass.cpp)
# The daemon's second estimation thread (ParallelWorker, internal to src/daemon) for
# ReplayStepContinuousTwoThreads, which times onFrame() as divsd runs it.
target_include_directories(divs-bench PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_link_libraries(divs-bench PRIVATE divsnav_nav divsnav_core divsnav_daemon_core
                      divsnav_warnings benchmark::benchmark opencv_core opencv_imgproc)
install(TARGETS divs-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The synthetic flight log (a teach and an hour-long replay at divsd's rates, through the
# project's writers) and divs-report-bench, which times the review report on it; the review
# tests run divs-report on a shorter one of the same shape.
find_package(nlohmann_json 3 REQUIRED)
add_library(divsnav_synthetic_flight_log STATIC synthetic_flight_log.cpp)
target_include_directories(divsnav_synthetic_flight_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_synthetic_flight_log PUBLIC divsnav_flight_log divsnav_log
                      PRIVATE nlohmann_json::nlohmann_json divsnav_warnings)
add_executable(divs-report-bench report_bench.cpp)
target_link_libraries(divs-report-bench PRIVATE divsnav_synthetic_flight_log divsnav_review
                      divsnav_warnings benchmark::benchmark)
