# divs-sim: closed-loop teach and replay in the simulated world (run, sweep, fig8).
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
add_executable(divs-sim main.cpp)
target_link_libraries(divs-sim PRIVATE divsnav_sim_robot divsnav_review_sim divsnav_common divsnav_warnings
                                       CLI11::CLI11 Threads::Threads)
install(TARGETS divs-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
