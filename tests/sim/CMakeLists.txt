# Simulator tests: the world (world.cmake) and the robot and closed loop (robot.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/world.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/robot.cmake OPTIONAL)
