# SpscRing and LatestSlot: unit tests, a two-thread stress test (in the normal build and again
# under ThreadSanitizer) and the allocation count.
add_executable(test_pipeline test_spsc_ring.cpp test_spsc_byte_ring.cpp test_latest_slot.cpp
  stress_test.cpp)
target_link_libraries(test_pipeline PRIVATE divsnav_pipeline divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_pipeline PROPERTIES LABELS pipeline DISCOVERY_TIMEOUT 60)

# Its own executable: it links the counting operator new (tests/support).
add_executable(test_pipeline_allocations test_pipeline_allocations.cpp)
target_link_libraries(test_pipeline_allocations PRIVATE divsnav_pipeline divsnav_warnings
                      divsnav_test_allocation_counter GTest::gtest_main)
gtest_discover_tests(test_pipeline_allocations PROPERTIES LABELS pipeline DISCOVERY_TIMEOUT 60)

# The stress test again with -fsanitize=thread (labels pipeline, tsan): ThreadSanitizer checks
# that the acquire/release pairs really order the slots. Only this executable is instrumented;
# gtest is not, which TSan allows (it only misses races inside gtest). TSan cannot be combined
# with ASan (tools/check's DIVSNAV_SANITIZE build) nor with the libFuzzer build, so it is left
# out of those; GCC's runtime is libtsan2 (tools/debian-packages.txt).
if(NOT DIVSNAV_SANITIZE AND NOT DIVSNAV_LIBFUZZER)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS -fsanitize=thread)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=thread)
  check_cxx_source_compiles("int main() { return 0; }" DIVSNAV_HAVE_TSAN)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT DIVSNAV_HAVE_TSAN)
    message(FATAL_ERROR "-fsanitize=thread does not link: install libtsan2 (tools/setup does)")
  endif()
  add_executable(test_pipeline_stress_tsan stress_test.cpp test_spsc_byte_ring.cpp)
  target_link_libraries(test_pipeline_stress_tsan PRIVATE divsnav_pipeline divsnav_warnings
                        GTest::gtest_main)
  # -O1 keeps TSan's instrumented loads and stores fast without optimising the test's own
  # checks into something else; -g for readable reports.
  target_compile_options(test_pipeline_stress_tsan PRIVATE -fsanitize=thread -O1 -g)
  target_link_options(test_pipeline_stress_tsan PRIVATE -fsanitize=thread)
  gtest_discover_tests(test_pipeline_stress_tsan TEST_PREFIX tsan.
    PROPERTIES LABELS "pipeline;tsan" TIMEOUT 120
               ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1"
    DISCOVERY_TIMEOUT 60)
endif()
