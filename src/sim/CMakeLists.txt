# Simulator: the rendered world (world.cmake) and the virtual robot (robot.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/world.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/robot.cmake OPTIONAL)

# The live simulated robot of `divsd --sim` (issue 10): the world stepped on a thread of its
# own at K x wall speed, behind a scaled clock and thread-safe camera, CAN bus and button.
find_package(Threads REQUIRED)
set(DIVSNAV_SIM_LIVE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/live_clock.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/live_devices.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/live_robot.cpp
  CACHE INTERNAL "sources of divsnav_sim_live (tests/sim builds them again under TSan)")
add_library(divsnav_sim_live STATIC ${DIVSNAV_SIM_LIVE_SOURCES})
target_include_directories(divsnav_sim_live PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_sim_live
  PUBLIC divsnav_sim_robot divsnav_hw_debouncer divsnav_pipeline Threads::Threads
  PRIVATE divsnav_common divsnav_warnings)
