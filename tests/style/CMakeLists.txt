# Style gates, run by ctest like every other test: clang-format over every C/C++ file the
# repository tracks, and clang-tidy (warnings as errors, .clang-tidy at the root) over the
# libraries and tools listed below, which must stay clean of both.
find_program(CLANG_FORMAT NAMES clang-format-14 clang-format REQUIRED)
find_program(CLANG_TIDY NAMES clang-tidy-14 clang-tidy REQUIRED)
find_package(Git REQUIRED)

add_test(NAME style_clang_format
  COMMAND sh -c "${GIT_EXECUTABLE} ls-files -z -- '*.c' '*.h' '*.cpp' '*.hpp' | xargs -0 ${CLANG_FORMAT} --dry-run --Werror"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(style_clang_format PROPERTIES LABELS style)

# clang-tidy, one test per area so that `ctest -j` runs them side by side, each through
# clang_tidy_cached.cmake (a translation unit found clean is not checked again until it or
# anything it includes changes). Each test reports the area's own headers (--header-filter:
# include/divsnav/AREA/ and the area's private headers), so a header is checked, and a finding
# reported, by the area that owns it. src/sim and tools/divs-sim are not gated yet.
function(divsnav_clang_tidy_gate name header_filter)
  set(files_list ${CMAKE_CURRENT_BINARY_DIR}/clang_tidy_${name}.files)
  list(JOIN ARGN "\n" files)
  file(WRITE ${files_list} "${files}\n")
  add_test(NAME style_clang_tidy_${name}
    COMMAND ${CMAKE_COMMAND} -DCLANG_TIDY=${CLANG_TIDY} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DBUILD_DIR=${CMAKE_BINARY_DIR} -DHEADER_FILTER=${header_filter}
            -DFILES_LIST=${files_list} -P ${CMAKE_CURRENT_SOURCE_DIR}/clang_tidy_cached.cmake
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(style_clang_tidy_${name} PROPERTIES LABELS style TIMEOUT 1200)
endfunction()

foreach(area IN ITEMS core common config hardware log review nav)
  file(GLOB ${area}_sources ${PROJECT_SOURCE_DIR}/src/${area}/*.cpp)
  divsnav_clang_tidy_gate(${area} "/(include/divsnav/${area}|src/${area})/" ${${area}_sources})
endforeach()

# The daemon, the largest area, in two halves (a cold check of all of it takes over ten minutes).
file(GLOB daemon_sources ${PROJECT_SOURCE_DIR}/src/daemon/*.cpp)
list(LENGTH daemon_sources daemon_count)
math(EXPR daemon_half "${daemon_count} / 2")
list(SUBLIST daemon_sources 0 ${daemon_half} daemon_first)
list(SUBLIST daemon_sources ${daemon_half} -1 daemon_second)
divsnav_clang_tidy_gate(daemon_1 "/(include/divsnav/daemon|src/daemon)/" ${daemon_first})
divsnav_clang_tidy_gate(daemon_2 "/(include/divsnav/daemon|src/daemon)/" ${daemon_second})

# The pipeline is header-only: clang-tidy checks its headers as translation units of their own
# (the compile command is taken from the nearest source in compile_commands.json; no cache).
file(GLOB pipeline_headers ${PROJECT_SOURCE_DIR}/include/divsnav/pipeline/*.h)
divsnav_clang_tidy_gate(pipeline "/include/divsnav/pipeline/" ${pipeline_headers})

foreach(tool IN ITEMS divsctl divs-eval divs-report divs-fwsim)
  file(GLOB ${tool}_sources ${PROJECT_SOURCE_DIR}/tools/${tool}/*.cpp)
  divsnav_clang_tidy_gate(${tool} "/tools/${tool}/" ${${tool}_sources})
endforeach()
