# The daemon (divsd). So far: where it keeps what (DESIGN.md §4), pure and tested on its own.
add_library(divsnav_daemon_paths STATIC daemon_paths.cpp)
target_include_directories(divsnav_daemon_paths PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_paths PRIVATE divsnav_warnings)
# Its configuration file (config/divsd.toml): parse, validate, print. Pure; no devices.
add_library(divsnav_daemon_config STATIC daemon_config.cpp)
target_include_directories(divsnav_daemon_config PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_config
  PUBLIC divsnav_config divsnav_core divsnav_nav
  PRIVATE divsnav_daemon_paths divsnav_warnings)
