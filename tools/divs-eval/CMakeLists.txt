find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(CLI11 REQUIRED)

# The synthetic corridor (synthetic_corridor.h): shared by divs-eval and the tests. Sequence
# folders themselves are divsnav_sequence_folder (src/common), brought along for its users.
add_library(divsnav_eval INTERFACE)
target_include_directories(divsnav_eval INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_eval INTERFACE divsnav_core divsnav_sequence_folder opencv_core
                      opencv_imgproc opencv_imgcodecs)

add_executable(divs-eval main.cpp)
target_link_libraries(divs-eval PRIVATE divsnav_eval divsnav_common divsnav_warnings CLI11::CLI11)
install(TARGETS divs-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
