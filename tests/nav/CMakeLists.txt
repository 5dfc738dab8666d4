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
