# divs-fwsim: the firmware model on a SocketCAN interface (vcan0, can0) for candump/cansend users.
find_package(CLI11 REQUIRED)
add_executable(divs-fwsim main.cpp)
target_link_libraries(divs-fwsim PRIVATE divsnav_firmware_model divsnav_hw_can divsnav_common
                      divsnav_can_protocol divsnav_warnings CLI11::CLI11)
install(TARGETS divs-fwsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
