# Fuzz targets for every parser (DESIGN.md §6). Each target defines LLVMFuzzerTestOneInput;
# in the normal build it links the deterministic driver and runs as a ctest test (label fuzz)
# over its corpus plus seeded mutations, also under ASan/UBSan in tools/check. With clang and
# -DDIVSNAV_LIBFUZZER=ON (root CMakeLists.txt: it instruments every project library the targets
# reach) they link libFuzzer instead, for coverage-guided runs by hand (README, "Fuzzing").

add_library(divsnav_fuzz_driver OBJECT fuzz_driver.cpp)
target_link_libraries(divsnav_fuzz_driver PRIVATE divsnav_warnings)

# divsnav_add_fuzz_target(<name> SOURCES <files> LIBRARIES <targets> [ITERATIONS n])
function(divsnav_add_fuzz_target name)
  cmake_parse_arguments(FUZZ "" "ITERATIONS" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT FUZZ_ITERATIONS)
    set(FUZZ_ITERATIONS 20000)
  endif()
  add_executable(fuzz_${name} ${FUZZ_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${FUZZ_LIBRARIES} divsnav_warnings)
  if(DIVSNAV_LIBFUZZER)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_link_libraries(fuzz_${name} PRIVATE divsnav_fuzz_driver)
    add_test(NAME fuzz_${name}
      COMMAND fuzz_${name} --iterations ${FUZZ_ITERATIONS}
              ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endfunction()

divsnav_add_fuzz_target(odometry_csv SOURCES fuzz_odometry_csv.cpp LIBRARIES divsnav_sequence_folder)

# The coverage-guided mode itself (labels fuzz, libfuzzer): a clang build of the targets against
# libFuzzer in build/libfuzzer, whose targets must see the library code they call. Not in a
# libFuzzer build itself.
if(NOT DIVSNAV_LIBFUZZER)
  add_test(NAME fuzz_libfuzzer_coverage
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/libfuzzer_coverage_test.sh ${PROJECT_SOURCE_DIR}
            ${CMAKE_BINARY_DIR}/libfuzzer)
  set_tests_properties(fuzz_libfuzzer_coverage PROPERTIES LABELS "fuzz;libfuzzer" TIMEOUT 1200)
endif()
divsnav_add_fuzz_target(daemon_config SOURCES fuzz_daemon_config.cpp
  LIBRARIES divsnav_daemon_config)

divsnav_add_fuzz_target(route_file SOURCES fuzz_route_file.cpp LIBRARIES divsnav_route_store
                        ITERATIONS 50000)

divsnav_add_fuzz_target(control_request SOURCES fuzz_control_request.cpp
                        LIBRARIES divsnav_daemon_control)
