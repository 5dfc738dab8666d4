# Camera backend tests: host-only (formats, decoders, refusals) and, in the qemu guest against
# vivid's output → capture loopback (GREY, YUYV, stall, unplug) and v4l2loopback (MJPEG), label
# "kernel".
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

add_executable(test_camera_formats ${CMAKE_CURRENT_LIST_DIR}/test_camera_formats.cpp)
target_link_libraries(test_camera_formats PRIVATE divsnav_hw_camera divsnav_warnings
                      PkgConfig::TURBOJPEG GTest::gtest_main)
gtest_discover_tests(test_camera_formats PROPERTIES LABELS hardware DISCOVERY_TIMEOUT 60)

add_executable(test_v4l2_camera_vivid
  ${CMAKE_CURRENT_LIST_DIR}/test_v4l2_camera_vivid.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_v4l2_camera_loopback.cpp
  ${CMAKE_CURRENT_LIST_DIR}/vivid_loopback.cpp
  ${CMAKE_CURRENT_LIST_DIR}/vivid_output.cpp)
target_link_libraries(test_v4l2_camera_vivid PRIVATE divsnav_hw_camera divsnav_common divsnav_warnings
                      divsnav_test_allocation_counter
                      PkgConfig::TURBOJPEG GTest::gtest_main)
if(COMMAND divsnav_add_kernel_test)
  divsnav_add_kernel_test(NAME camera_vivid COMMAND $<TARGET_FILE:test_v4l2_camera_vivid>
                          SETUP vivid,loopback TIMEOUT 180)
endif()
