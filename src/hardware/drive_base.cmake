# The host's link to the drive base, in its two roles, linked by the daemon and the simulator
# alike (any hw::CanBus; no SocketCAN in here):
#  divsnav_hw_drive_base  OdometryReceiver (CAN rx → encoder samples → nav::WheelOdometry →
#                         msg::Odometry) and WheelCommandSender (velocity command → wheel
#                         speeds → SET_WHEEL_VELOCITY).
add_library(divsnav_hw_drive_base STATIC
  ${CMAKE_CURRENT_LIST_DIR}/odometry_receiver.cpp
  ${CMAKE_CURRENT_LIST_DIR}/wheel_command_sender.cpp)
target_include_directories(divsnav_hw_drive_base PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_drive_base
  PUBLIC divsnav_hw_motor_controller divsnav_nav
  PRIVATE divsnav_warnings)
set_target_properties(divsnav_hw_drive_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
