# clang-tidy over a list of files, remembering the files it found clean, the way ccache
# remembers compilations: cmake -P this script with
#   -DCLANG_TIDY=<clang-tidy>  -DSOURCE_DIR=<repository>  -DBUILD_DIR=<build with
#   compile_commands.json>  -DHEADER_FILTER=<regex>  -DFILES_LIST=<file naming one file a line>
#
# Why: clang-tidy takes 5-30 s a translation unit, about half an hour of CPU for the whole
# repository, and most runs (every CI run, every local ctest) check sources that have not
# changed since the last run. A translation unit is checked again only when something its
# result depends on has changed. Its key hashes: clang-tidy's version, .clang-tidy, the header
# filter, the compile command and the preprocessed translation unit with comments and macro
# definitions kept (-E -C -dD: the source, every header it includes, NOLINT comments included),
# with the repository's and the build's paths replaced by placeholders, so that a clean clone
# elsewhere (CI) finds the same keys. Only clean results are remembered: a finding is reported
# on every run until it is fixed. A file without a compile command (a header checked on its
# own) is always checked.
#
# The cache is $DIVSNAV_CLANG_TIDY_CACHE, else $XDG_CACHE_HOME/divsnav/clang-tidy, else
# ~/.cache/divsnav/clang-tidy; DIVSNAV_CLANG_TIDY_CACHE=off checks everything. Each entry is an
# empty file named by its key.
cmake_minimum_required(VERSION 3.19)

foreach(required CLANG_TIDY SOURCE_DIR BUILD_DIR HEADER_FILTER FILES_LIST)
  if(NOT DEFINED ${required})
    message(FATAL_ERROR "clang_tidy_cached.cmake: -D${required}=... is required")
  endif()
endforeach()

if(DEFINED ENV{DIVSNAV_CLANG_TIDY_CACHE})
  set(cache_dir "$ENV{DIVSNAV_CLANG_TIDY_CACHE}")
elseif(DEFINED ENV{XDG_CACHE_HOME})
  set(cache_dir "$ENV{XDG_CACHE_HOME}/divsnav/clang-tidy")
elseif(DEFINED ENV{HOME})
  set(cache_dir "$ENV{HOME}/.cache/divsnav/clang-tidy")
else()
  set(cache_dir "off")
endif()
if(NOT cache_dir STREQUAL "off")
  file(MAKE_DIRECTORY "${cache_dir}")
endif()

execute_process(COMMAND "${CLANG_TIDY}" --version OUTPUT_VARIABLE tidy_version
                RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "clang_tidy_cached.cmake: ${CLANG_TIDY} --version failed")
endif()
file(READ "${SOURCE_DIR}/.clang-tidy" tidy_config)
file(READ "${BUILD_DIR}/compile_commands.json" compile_commands)
file(STRINGS "${FILES_LIST}" files)

# The paths that differ between two checkouts of the same commit, the build's first (it is
# usually inside the repository).
function(normalize text out)
  string(REPLACE "${BUILD_DIR}" "<build>" text "${text}")
  string(REPLACE "${SOURCE_DIR}" "<source>" text "${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

# The compile command of \a file in compile_commands.json (CMake writes one "command" string
# before each "file"), unescaped from JSON, or "" when it has none.
function(compile_command file out)
  set(${out} "" PARENT_SCOPE)
  string(FIND "${compile_commands}" "\"file\": \"${file}\"" at)
  if(at EQUAL -1)
    return()
  endif()
  string(SUBSTRING "${compile_commands}" 0 ${at} before)
  string(FIND "${before}" "\"command\": \"" command_at REVERSE)
  if(command_at EQUAL -1)
    return()
  endif()
  math(EXPR command_at "${command_at} + 12")
  string(SUBSTRING "${before}" ${command_at} -1 command)
  string(FIND "${command}" "\",\n" end)
  string(SUBSTRING "${command}" 0 ${end} command)
  string(REPLACE "\\\"" "\"" command "${command}")
  string(REPLACE "\\\\" "\\" command "${command}")
  set(${out} "${command}" PARENT_SCOPE)
endfunction()

set(failed "")
set(checked 0)
set(remembered 0)
foreach(file IN LISTS files)
  set(key "")
  compile_command("${file}" command)
  if(NOT cache_dir STREQUAL "off" AND NOT command STREQUAL "")
    # The preprocessed unit: the compile command with -o OBJECT -c SOURCE replaced.
    separate_arguments(arguments UNIX_COMMAND "${command}")
    set(preprocess "")
    set(skip_next FALSE)
    foreach(argument IN LISTS arguments)
      if(skip_next)
        set(skip_next FALSE)
      elseif(argument STREQUAL "-o" OR argument STREQUAL "-c")
        set(skip_next TRUE)
      else()
        list(APPEND preprocess "${argument}")
      endif()
    endforeach()
    string(SHA256 unit_name "${file}")
    set(unit "${cache_dir}/unit-${unit_name}.i")
    execute_process(COMMAND ${preprocess} -E -C -dD "${file}" -o "${unit}"
                    WORKING_DIRECTORY "${BUILD_DIR}" RESULT_VARIABLE status
                    ERROR_QUIET)
    if(status EQUAL 0)
      file(READ "${unit}" unit_text)
      normalize("${unit_text}" unit_text)
      normalize("${command}" normalized_command)
      normalize("${file}" normalized_file)
      string(SHA256 key "${tidy_version}\n${tidy_config}\n${HEADER_FILTER}\n${normalized_file}\n${normalized_command}\n${unit_text}")
    endif()
    file(REMOVE "${unit}")
  endif()
  if(NOT key STREQUAL "" AND EXISTS "${cache_dir}/${key}")
    math(EXPR remembered "${remembered} + 1")
    continue()
  endif()
  math(EXPR checked "${checked} + 1")
  execute_process(COMMAND "${CLANG_TIDY}" -p "${BUILD_DIR}" --quiet
                          "--header-filter=${HEADER_FILTER}" "${file}"
                  WORKING_DIRECTORY "${SOURCE_DIR}" RESULT_VARIABLE status
                  OUTPUT_VARIABLE output ERROR_VARIABLE errors)
  if(status EQUAL 0)
    if(NOT key STREQUAL "")
      file(TOUCH "${cache_dir}/${key}")
    endif()
  else()
    message("${output}${errors}")
    list(APPEND failed "${file}")
  endif()
endforeach()

list(LENGTH files total)
message("clang-tidy: ${checked} of ${total} files checked, ${remembered} clean since an "
        "earlier run with the same key (cache: ${cache_dir})")
if(failed)
  string(REPLACE ";" "\n  " failed "${failed}")
  message(FATAL_ERROR "clang-tidy findings in:\n  ${failed}")
endif()
