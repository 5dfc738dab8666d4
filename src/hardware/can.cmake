# SocketCAN backend, the motor-controller protocol client, and wheel odometry.
#  divsnav_wheel_odometry  pure dead reckoning from encoder counts (no Linux headers, no I/O):
#                          shared by the daemon and the simulator.
#  divsnav_hw_can          SocketCanBus (hw::CanBus on a raw CAN socket) and
#                          MotorControllerClient (the firmware_iface protocol on any CanBus).
add_library(divsnav_wheel_odometry STATIC ${CMAKE_CURRENT_LIST_DIR}/wheel_odometry.cpp)
target_include_directories(divsnav_wheel_odometry PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_wheel_odometry PRIVATE divsnav_warnings)
set_target_properties(divsnav_wheel_odometry PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_hw_can STATIC
  ${CMAKE_CURRENT_LIST_DIR}/socketcan_bus.cpp
  ${CMAKE_CURRENT_LIST_DIR}/motor_controller_client.cpp)
target_include_directories(divsnav_hw_can PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_can
  PUBLIC divsnav_wheel_odometry
  PRIVATE divsnav_common divsnav_can_protocol divsnav_warnings)
set_target_properties(divsnav_hw_can PROPERTIES POSITION_INDEPENDENT_CODE ON)
