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
  test_distance_scale.cpp)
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
