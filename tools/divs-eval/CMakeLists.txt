find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(CLI11 REQUIRED)

# Sequence folders and the synthetic corridor: shared by divs-eval and the tests.
add_library(divsnav_eval STATIC sequence.cpp)
target_include_directories(divsnav_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_eval PUBLIC divsnav_core opencv_core opencv_imgproc opencv_imgcodecs
                      PRIVATE divsnav_warnings)

add_executable(divs-eval main.cpp)
target_link_libraries(divs-eval PRIVATE divsnav_eval divsnav_warnings CLI11::CLI11)
install(TARGETS divs-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
