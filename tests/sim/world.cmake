# Tests of the simulated world, camera model and renderer (issue 3), plus the render benchmark.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(test_sim_world
  ${CMAKE_CURRENT_LIST_DIR}/test_camera_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_world.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_renderer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_ground_profile.cpp)
target_link_libraries(test_sim_world PRIVATE divsnav_sim_world divsnav_core divsnav_warnings opencv_core
                      opencv_imgproc opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_sim_world PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Its own executable: it replaces the global operator new to count allocations.
add_executable(test_sim_renderer_allocations ${CMAKE_CURRENT_LIST_DIR}/test_renderer_allocations.cpp)
target_link_libraries(test_sim_renderer_allocations PRIVATE divsnav_sim_world divsnav_warnings
                      divsnav_test_allocation_counter
                      GTest::gtest_main)
gtest_discover_tests(test_sim_renderer_allocations PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Render time per preset; built by default, run by hand (no test runs it).
find_package(benchmark REQUIRED)
add_executable(divs-sim-bench-render ${CMAKE_CURRENT_LIST_DIR}/bench_renderer.cpp)
target_link_libraries(divs-sim-bench-render PRIVATE divsnav_sim_world divsnav_warnings
                      benchmark::benchmark_main)
