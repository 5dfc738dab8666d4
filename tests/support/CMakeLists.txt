# Shared test support. The allocation counter replaces the global operator new, so it is an
# object library: linked into an executable, its definitions always win over libstdc++'s.
add_library(divsnav_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(divsnav_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_test_allocation_counter PRIVATE divsnav_warnings)

# A test's scratch directory under the temporary directory, removed after the test unless it
# failed (header only).
add_library(divsnav_test_scratch_dir INTERFACE)
target_include_directories(divsnav_test_scratch_dir INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_test_scratch_dir INTERFACE GTest::gtest)

add_executable(test_scratch_dir test_scratch_dir.cpp)
target_link_libraries(test_scratch_dir PRIVATE divsnav_test_scratch_dir divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_scratch_dir PROPERTIES LABELS common DISCOVERY_TIMEOUT 60)
