# Teach button: a GPIO line through libgpiod 1.6's C++ bindings, with a pure debouncer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)

add_library(divsnav_hw_button STATIC
  ${CMAKE_CURRENT_LIST_DIR}/debouncer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/gpio_button.cpp)
target_include_directories(divsnav_hw_button PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_hw_button PRIVATE divsnav_warnings PkgConfig::GPIODCXX)
set_target_properties(divsnav_hw_button PROPERTIES POSITION_INDEPENDENT_CODE ON)
