# The common services: the clock and unit constants, atomic files, sequence folders.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

add_executable(test_common test_clock.cpp test_atomic_file.cpp test_sequence_folder.cpp)
target_link_libraries(test_common PRIVATE divsnav_common divsnav_sequence_folder divsnav_warnings
                      divsnav_test_scratch_dir
                      opencv_core opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_common PROPERTIES LABELS common DISCOVERY_TIMEOUT 60)
