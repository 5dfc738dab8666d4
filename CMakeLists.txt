# divsnav — teach-and-replay navigation with Differential Visual Streams.
# Each area (core, nav, hardware, daemon, sim, tools, tests) keeps its own CMakeLists.txt;
# this file sets the toolchain rules once and pulls the areas in.
cmake_minimum_required(VERSION 3.25)
project(divsnav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(DIVSNAV_WERROR "Treat warnings as errors (tools/setup and tools/check turn it on)" OFF)
option(DIVSNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DIVSNAV_LIBFUZZER "Coverage-guided fuzzing: libFuzzer fuzz targets (clang only)" OFF)

# Project-wide warning set. Third-party headers come in as SYSTEM through their imported targets,
# so OpenCV's C++20 warnings never reach us and we never lower our own level for them.
add_library(divsnav_warnings INTERFACE)
target_compile_options(divsnav_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wnull-dereference
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${DIVSNAV_WERROR}>:-Werror>)
# No fused multiply-adds the source does not spell: GCC contracts a·b + c into an FMA wherever
# the target has one (AVX-512 and AVX2+FMA functions, every aarch64 build), even in ISO C++
# mode, and an FMA rounds once where the source rounds twice. The core's results must not
# depend on the SIMD level or the architecture (every level is tested bit-exact).
add_compile_options(-ffp-contract=off)
if(DIVSNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer is guided by the coverage of the code a target reaches, not only of the target's own
# file: every project object gets libFuzzer's coverage instrumentation (fuzzer-no-link), every
# program links its runtime, and the fuzz targets (tests/fuzz) add libFuzzer's main. Without
# the libraries instrumented the odometry CSV target sees 37 edges instead of 259.
if(DIVSNAV_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DIVSNAV_LIBFUZZER needs clang: -DCMAKE_C_COMPILER=clang "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang libclang-rt-14-dev)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

enable_testing()
include(GNUInstallDirs)

# Areas, in dependency order. An area joins the build when its directory has a CMakeLists.txt.
set(DIVSNAV_AREAS
  firmware_iface
  src/core src/common src/log src/review src/pipeline src/config src/nav src/hardware src/sim src/daemon
  tools
  systemd
  tests)
foreach(area IN LISTS DIVSNAV_AREAS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
