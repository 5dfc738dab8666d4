# Status LED: the mode's blink pattern (pure logic) and a GPIO output line (GPIO character
# device; libgpiod 1.6's C++ bindings find the line).
if(NOT TARGET PkgConfig::GPIODCXX)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)
endif()

# The pattern on its own, so the simulated LED and the daemon share it without libgpiod.
add_library(divsnav_hw_led_pattern STATIC ${CMAKE_CURRENT_LIST_DIR}/led_pattern.cpp)
target_include_directories(divsnav_hw_led_pattern PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_led_pattern PRIVATE divsnav_warnings)
set_target_properties(divsnav_hw_led_pattern PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_hw_status_led STATIC ${CMAKE_CURRENT_LIST_DIR}/status_led.cpp)
target_include_directories(divsnav_hw_status_led PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_status_led
  PUBLIC divsnav_hw_led_pattern
  PRIVATE divsnav_warnings PkgConfig::GPIODCXX)
set_target_properties(divsnav_hw_status_led PROPERTIES POSITION_INDEPENDENT_CODE ON)
