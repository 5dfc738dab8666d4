# divsctl: divsd's command-line client over the control socket (DESIGN.md §4).
find_package(CLI11 REQUIRED)
add_executable(divsctl main.cpp human_output.cpp)
target_link_libraries(divsctl PRIVATE divsnav_daemon_control divsnav_daemon_paths divsnav_warnings
                      CLI11::CLI11)
install(TARGETS divsctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
