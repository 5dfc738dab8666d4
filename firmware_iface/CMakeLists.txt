# firmware_iface — the CAN protocol between divsd and the motor-controller firmware.
#  divsnav_can_protocol   the C header divsnav_can.h (C99, header only; the microcontroller's
#                         firmware includes the same file) and the DBC describing it.
#  divsnav_firmware_model a host-built, deterministic model of that firmware, included as
#                         "firmware_iface/model/firmware_model.h"; used by
#                         the simulator, the tests and tools/divs-fwsim.
add_library(divsnav_can_protocol INTERFACE)
target_include_directories(divsnav_can_protocol INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
# Where the DBC lives, for the tests that check it against the C header.
set(DIVSNAV_CAN_DBC ${CMAKE_CURRENT_SOURCE_DIR}/divsnav_can.dbc CACHE INTERNAL "divsnav CAN DBC")

add_library(divsnav_firmware_model STATIC model/firmware_model.cpp)
target_include_directories(divsnav_firmware_model
  PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_firmware_model
  PUBLIC divsnav_can_protocol
  PRIVATE divsnav_warnings)
set_target_properties(divsnav_firmware_model PROPERTIES POSITION_INDEPENDENT_CODE ON)
