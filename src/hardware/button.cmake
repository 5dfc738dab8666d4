# Teach button: a GPIO line through libgpiod 1.6's C++ bindings, with a pure debouncer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)

# The debouncer on its own (pure logic), so the simulated button shares it without libgpiod.
add_library(divsnav_hw_debouncer STATIC ${CMAKE_CURRENT_LIST_DIR}/debouncer.cpp)
target_include_directories(divsnav_hw_debouncer PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_debouncer PRIVATE divsnav_warnings)
set_target_properties(divsnav_hw_debouncer PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(divsnav_hw_button STATIC ${CMAKE_CURRENT_LIST_DIR}/gpio_button.cpp)
target_include_directories(divsnav_hw_button PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_button
  PUBLIC divsnav_hw_debouncer
  PRIVATE divsnav_common divsnav_warnings PkgConfig::GPIODCXX)
set_target_properties(divsnav_hw_button PROPERTIES POSITION_INDEPENDENT_CODE ON)
