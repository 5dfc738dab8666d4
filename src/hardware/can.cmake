# CAN: the motor-controller protocol client and the SocketCAN backend, as separate libraries so
# that the simulator links the protocol without the SocketCAN backend.
#  divsnav_hw_motor_controller  MotorControllerReceiver / MotorControllerTransmitter: the
#                               firmware_iface protocol on any hw::CanBus (no socket code).
#  divsnav_hw_socketcan         SocketCanBus: hw::CanBus on a Linux CAN_RAW socket.
#  divsnav_hw_can               both (the daemon, divs-fwsim, the CAN tests).
add_library(divsnav_hw_motor_controller STATIC
  ${CMAKE_CURRENT_LIST_DIR}/motor_controller_receiver.cpp
  ${CMAKE_CURRENT_LIST_DIR}/motor_controller_transmitter.cpp)
target_include_directories(divsnav_hw_motor_controller PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_motor_controller PRIVATE divsnav_can_protocol divsnav_warnings)
set_target_properties(divsnav_hw_motor_controller PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_hw_socketcan STATIC ${CMAKE_CURRENT_LIST_DIR}/socketcan_bus.cpp)
target_include_directories(divsnav_hw_socketcan PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_socketcan PRIVATE divsnav_common divsnav_warnings)
set_target_properties(divsnav_hw_socketcan PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_hw_can INTERFACE)
target_link_libraries(divsnav_hw_can INTERFACE divsnav_hw_motor_controller divsnav_hw_socketcan)
