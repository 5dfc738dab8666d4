find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(divs-bench main.cpp)
target_link_libraries(divs-bench PRIVATE divsnav_nav divsnav_core divsnav_warnings
                      benchmark::benchmark opencv_core opencv_imgproc)
install(TARGETS divs-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
