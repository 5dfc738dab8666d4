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

# clang-tidy, one test per area so that `ctest -j` runs them side by side. Each test reports the
# area's own headers (--header-filter: include/divsnav/AREA/ and the area's private headers), so
# a header is checked, and a finding reported, by the area that owns it. src/nav, src/sim and
# tools/divs-sim are not gated yet.
function(divsnav_clang_tidy_gate name header_filter)
  add_test(NAME style_clang_tidy_${name}
    COMMAND ${CLANG_TIDY} -p ${CMAKE_BINARY_DIR} --quiet --header-filter=${header_filter} ${ARGN}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(style_clang_tidy_${name} PROPERTIES LABELS style TIMEOUT 900)
endfunction()

foreach(area IN ITEMS core common config hardware log review daemon)
  file(GLOB ${area}_sources ${PROJECT_SOURCE_DIR}/src/${area}/*.cpp)
  divsnav_clang_tidy_gate(${area} "/(include/divsnav/${area}|src/${area})/" ${${area}_sources})
endforeach()

# The pipeline is header-only: clang-tidy checks its headers as translation units of their own
# (the compile command is taken from the nearest source in compile_commands.json).
file(GLOB pipeline_headers ${PROJECT_SOURCE_DIR}/include/divsnav/pipeline/*.h)
divsnav_clang_tidy_gate(pipeline "/include/divsnav/pipeline/" ${pipeline_headers})

foreach(tool IN ITEMS divsctl divs-eval divs-report divs-fwsim)
  file(GLOB ${tool}_sources ${PROJECT_SOURCE_DIR}/tools/${tool}/*.cpp)
  divsnav_clang_tidy_gate(${tool} "/tools/${tool}/" ${${tool}_sources})
endforeach()
