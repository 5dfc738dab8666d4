# divs-report: the review report (a self-contained index.html) of a flight log.
find_package(CLI11 REQUIRED)
add_executable(divs-report main.cpp)
target_link_libraries(divs-report PRIVATE divsnav_review divsnav_common divsnav_warnings CLI11::CLI11)
install(TARGETS divs-report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
