# Simulator: the rendered world (world.cmake) and the virtual robot (robot.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/world.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/robot.cmake OPTIONAL)
