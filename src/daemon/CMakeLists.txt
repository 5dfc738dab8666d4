# The daemon (divsd). So far: where it keeps what (DESIGN.md §4), pure and tested on its own.
add_library(divsnav_daemon_paths STATIC daemon_paths.cpp)
target_include_directories(divsnav_daemon_paths PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_paths PRIVATE divsnav_warnings)

# The route store: route files (versioned binary, CRC-32C per block) and the routes directory
# with its atomic saves and the teach's checkpoint writer (issue 10, "Route store").
add_library(divsnav_route_store STATIC crc32c.cpp route_file.cpp route_store.cpp)
target_include_directories(divsnav_route_store PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_route_store PUBLIC divsnav_nav PRIVATE divsnav_daemon_paths
                      divsnav_warnings)
