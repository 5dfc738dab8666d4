# Simulator tests: the world (world.cmake) and the robot and closed loop (robot.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/world.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/robot.cmake OPTIONAL)

# Closed loop with a pitched camera mounted ahead of the turning centre (the floor's geometry).
add_executable(test_sim_closed_loop_pitch ${CMAKE_CURRENT_SOURCE_DIR}/test_closed_loop_pitch.cpp)
target_link_libraries(test_sim_closed_loop_pitch PRIVATE divsnav_sim_robot divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_sim_closed_loop_pitch PROPERTIES LABELS sim TIMEOUT 60
                     DISCOVERY_TIMEOUT 60)

# The live simulated robot of `divsd --sim` (issue 10): its clock, and its backends used on
# real threads the way the daemon uses them.
find_package(Threads REQUIRED)
add_executable(test_sim_live_robot ${CMAKE_CURRENT_LIST_DIR}/test_live_robot.cpp)
target_link_libraries(test_sim_live_robot PRIVATE divsnav_sim_live divsnav_hw_drive_base
                      divsnav_common divsnav_warnings GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_sim_live_robot PROPERTIES LABELS sim TIMEOUT 60 DISCOVERY_TIMEOUT 60)
# Its own executable: it links the counting operator new (tests/support).
add_executable(test_sim_live_robot_allocations
               ${CMAKE_CURRENT_LIST_DIR}/test_live_robot_allocations.cpp)
target_link_libraries(test_sim_live_robot_allocations PRIVATE divsnav_sim_live
                      divsnav_hw_drive_base divsnav_test_allocation_counter divsnav_warnings
                      GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_sim_live_robot_allocations PROPERTIES LABELS sim TIMEOUT 60
                     DISCOVERY_TIMEOUT 60)
# The same tests with the live robot's own sources built again under -fsanitize=thread
# (labels sim, tsan): the world thread, the rings, the futex hand-overs and the control
# calls. The rest of the simulator is not instrumented (TSan allows that: it only misses races
# inside it, and it runs on the world thread alone). Not with ASan or libFuzzer builds.
if(NOT DIVSNAV_SANITIZE AND NOT DIVSNAV_LIBFUZZER)
  add_executable(test_sim_live_robot_tsan ${CMAKE_CURRENT_LIST_DIR}/test_live_robot.cpp
                 ${DIVSNAV_SIM_LIVE_SOURCES})
  target_include_directories(test_sim_live_robot_tsan PRIVATE ${PROJECT_SOURCE_DIR}/src/sim)
  target_link_libraries(test_sim_live_robot_tsan PRIVATE divsnav_sim_robot divsnav_hw_debouncer
                        divsnav_pipeline divsnav_hw_drive_base divsnav_common divsnav_warnings
                        GTest::gtest_main Threads::Threads)
  target_compile_options(test_sim_live_robot_tsan PRIVATE -fsanitize=thread -O1 -g)
  target_link_options(test_sim_live_robot_tsan PRIVATE -fsanitize=thread)
  gtest_discover_tests(test_sim_live_robot_tsan TEST_PREFIX tsan. DISCOVERY_TIMEOUT 60)
  # gtest_discover_tests (CMake 3.25) flattens a list-valued property ("sim;tsan" becomes
  # LABELS sim, then "tsan" is taken for a property name and the rest shifts), so the
  # properties are set by an include file that ctest reads after the discovered tests.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/test_sim_live_robot_tsan_properties.cmake
    "if(DEFINED test_sim_live_robot_tsan_TESTS)\n"
    "  set_tests_properties(\${test_sim_live_robot_tsan_TESTS} PROPERTIES LABELS \"sim;tsan\"\n"
    "    TIMEOUT 120 ENVIRONMENT \"TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
               ${CMAKE_CURRENT_BINARY_DIR}/test_sim_live_robot_tsan_properties.cmake)
endif()
