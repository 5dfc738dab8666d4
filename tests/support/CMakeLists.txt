# Shared test support. The allocation counter replaces the global operator new, so it is an
# object library: linked into an executable, its definitions always win over libstdc++'s.
add_library(divsnav_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(divsnav_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_test_allocation_counter PRIVATE divsnav_warnings)
