# The time base of the daemon's loops: hw::Clock and its CLOCK_MONOTONIC implementation (the
# simulated one is sim::SimClock).
add_library(divsnav_hw_clock STATIC ${CMAKE_CURRENT_LIST_DIR}/monotonic_clock.cpp)
target_include_directories(divsnav_hw_clock PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_clock PRIVATE divsnav_common divsnav_warnings)
set_target_properties(divsnav_hw_clock PROPERTIES POSITION_INDEPENDENT_CODE ON)
