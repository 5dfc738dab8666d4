# The virtual Yamabico and the closed loop (issue 3): physics, sim CAN bus, sim camera, host
# odometry, scenarios and the teach/replay runner behind divs-sim.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json REQUIRED)

# Simulated devices behind the hardware interfaces, without the renderer or OpenCV:
# sim::SimClock (hw::Clock on simulated time, header only) and sim::SimButton (hw::Button).
add_library(divsnav_sim_devices STATIC ${CMAKE_CURRENT_LIST_DIR}/sim_button.cpp)
target_include_directories(divsnav_sim_devices PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_sim_devices PUBLIC divsnav_hw_debouncer PRIVATE divsnav_warnings)
set_target_properties(divsnav_sim_devices PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_sim_robot STATIC
  ${CMAKE_CURRENT_LIST_DIR}/sim_can_bus.cpp
  ${CMAKE_CURRENT_LIST_DIR}/robot_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/sim_camera.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scenario.cpp
  ${CMAKE_CURRENT_LIST_DIR}/sweep_conditions.cpp
  ${CMAKE_CURRENT_LIST_DIR}/closed_loop.cpp)
target_include_directories(divsnav_sim_robot PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_sim_robot
  PUBLIC divsnav_nav divsnav_sim_world divsnav_firmware_model divsnav_hw_drive_base divsnav_core
         divsnav_flight_log
  PRIVATE divsnav_config divsnav_common divsnav_sequence_folder divsnav_warnings opencv_core opencv_imgproc opencv_imgcodecs)
target_link_libraries(divsnav_sim_robot PRIVATE nlohmann_json::nlohmann_json)
