# Simulator tests: the world (world.cmake) and the robot and closed loop (robot.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/world.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/robot.cmake OPTIONAL)

# Closed loop with a pitched camera mounted ahead of the turning centre (the floor's geometry).
add_executable(test_sim_closed_loop_pitch ${CMAKE_CURRENT_SOURCE_DIR}/test_closed_loop_pitch.cpp)
target_link_libraries(test_sim_closed_loop_pitch PRIVATE divsnav_sim_robot divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_sim_closed_loop_pitch PROPERTIES LABELS sim TIMEOUT 60
                     DISCOVERY_TIMEOUT 60)
