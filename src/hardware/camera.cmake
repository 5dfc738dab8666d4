# V4L2 camera backend: mmap streaming, GREY/YUYV/MJPEG to gray, unplug detection and reopen.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

add_library(divsnav_hw_camera STATIC
  ${CMAKE_CURRENT_LIST_DIR}/pixel_format.cpp
  ${CMAKE_CURRENT_LIST_DIR}/mjpeg_decoder.cpp
  ${CMAKE_CURRENT_LIST_DIR}/v4l2_camera.cpp)
target_include_directories(divsnav_hw_camera PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_camera PRIVATE divsnav_common divsnav_warnings PkgConfig::TURBOJPEG)
set_target_properties(divsnav_hw_camera PROPERTIES POSITION_INDEPENDENT_CODE ON)
