# Tests of the navigation library: route storage, teach recording, the replay state machine
# (paper manoeuvre, continuous law, curve pauses) and its allocation count.
add_executable(test_nav test_route.cpp test_replay_controller.cpp test_wheel_odometry.cpp
  test_odometry_history.cpp)
target_link_libraries(test_nav PRIVATE divsnav_nav divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_nav PROPERTIES LABELS nav DISCOVERY_TIMEOUT 60)

# Its own executable: it replaces the global operator new to count allocations.
add_executable(test_nav_allocations test_nav_allocations.cpp)
target_link_libraries(test_nav_allocations PRIVATE divsnav_nav divsnav_warnings
                      divsnav_test_allocation_counter GTest::gtest_main)
gtest_discover_tests(test_nav_allocations PROPERTIES LABELS nav DISCOVERY_TIMEOUT 60)

# The estimation and driving stages on two threads through the daemon's lock-free handoffs.
find_package(Threads REQUIRED)
add_executable(test_nav_stages test_stages_threaded.cpp)
target_link_libraries(test_nav_stages PRIVATE divsnav_nav divsnav_pipeline divsnav_warnings
                      GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_nav_stages PROPERTIES LABELS nav DISCOVERY_TIMEOUT 60)

# The start check (issue 13): the comparison on synthetic views, and on the simulator's
# pictures of the shipped scenarios around their routes' starts.
add_executable(test_nav_start_view test_start_view.cpp)
target_link_libraries(test_nav_start_view PRIVATE divsnav_nav divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_nav_start_view PROPERTIES LABELS nav DISCOVERY_TIMEOUT 60)
add_executable(test_nav_start_view_sim test_start_view_sim.cpp)
target_link_libraries(test_nav_start_view_sim PRIVATE divsnav_sim_robot divsnav_nav
                      divsnav_warnings GTest::gtest_main)
target_compile_definitions(test_nav_start_view_sim PRIVATE DIVSNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_nav_start_view_sim PROPERTIES LABELS nav TIMEOUT 120 DISCOVERY_TIMEOUT 60)
