# Style gates, run by ctest like every other test: clang-format over every C/C++ file the
# repository tracks, and clang-tidy (warnings as errors, .clang-tidy at the root) over the
# core and navigation libraries, which must stay clean of both.
find_program(CLANG_FORMAT NAMES clang-format-14 clang-format REQUIRED)
find_program(CLANG_TIDY NAMES clang-tidy-14 clang-tidy REQUIRED)
find_package(Git REQUIRED)

add_test(NAME style_clang_format
  COMMAND sh -c "${GIT_EXECUTABLE} ls-files -z -- '*.c' '*.h' '*.cpp' '*.hpp' | xargs -0 ${CLANG_FORMAT} --dry-run --Werror"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(style_clang_format PROPERTIES LABELS style)

file(GLOB core_sources ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_test(NAME style_clang_tidy_core
  COMMAND ${CLANG_TIDY} -p ${CMAKE_BINARY_DIR} --quiet ${core_sources}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(style_clang_tidy_core PROPERTIES LABELS style TIMEOUT 600)

file(GLOB nav_sources ${PROJECT_SOURCE_DIR}/src/nav/*.cpp)
add_test(NAME style_clang_tidy_nav
  COMMAND ${CLANG_TIDY} -p ${CMAKE_BINARY_DIR} --quiet ${nav_sources}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(style_clang_tidy_nav PROPERTIES LABELS style TIMEOUT 600)
