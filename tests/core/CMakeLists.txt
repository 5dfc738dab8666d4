find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_executable(test_core
  test_params.cpp
  test_frame_selector.cpp
  test_otsu.cpp
  test_divs_stream.cpp
  test_shift.cpp
  test_shift_property.cpp
  test_drift_estimator.cpp
  test_ground.cpp
  test_column_remap.cpp
  test_drift_filter.cpp
  test_difference_kernels.cpp
  test_distance_scale.cpp
  test_floor_to_int.cpp)
target_link_libraries(test_core PRIVATE divsnav_core divsnav_eval divsnav_warnings opencv_core opencv_imgproc
                      GTest::gtest_main)
# The SIMD kernels' internal header (tested at every level the CPU has).
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/src/core)
gtest_discover_tests(test_core PROPERTIES LABELS core DISCOVERY_TIMEOUT 60)

# Its own executable: it links the counting operator new (tests/support).
add_executable(test_core_allocations test_allocations.cpp)
target_link_libraries(test_core_allocations PRIVATE divsnav_core divsnav_eval divsnav_warnings
                      divsnav_test_allocation_counter opencv_core
                      GTest::gtest_main)
gtest_discover_tests(test_core_allocations PROPERTIES LABELS core DISCOVERY_TIMEOUT 60)

# divs-bench runs (a few benchmarks at 320x240, briefly: the figures are not checked here,
# only that it runs, with the daemon's second thread started and stopped, and prints the floor
# form it took and the ratios on stderr).
add_test(NAME divs_bench.runs_and_prints_the_ratios
  COMMAND sh -c "\"$0\" --benchmark_filter='(FloorWord8|Update|GroundGrid|ReplayStepVisualTwoThreads)/320x240' --benchmark_min_time=0.01 >/dev/null 2>\"$1\"; s=$?; cat \"$1\"; test $s -eq 0 && grep -q '^floor/320x240: fastest form ' \"$1\" && grep -q '^ratio Update/320x240 / Floor/320x240 = ' \"$1\""
          $<TARGET_FILE:divs-bench> ${CMAKE_CURRENT_BINARY_DIR}/divs_bench.err)
set_tests_properties(divs_bench.runs_and_prints_the_ratios PROPERTIES LABELS core TIMEOUT 120)
