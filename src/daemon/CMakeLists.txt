# The daemon (divsd). So far: where it keeps what (DESIGN.md §4), pure and tested on its own.
add_library(divsnav_daemon_paths STATIC daemon_paths.cpp)
target_include_directories(divsnav_daemon_paths PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_paths PRIVATE divsnav_warnings)

# The control socket (DESIGN.md §4 "divsd and divsctl"): the protocol shared by divsd and
# divsctl, and the daemon's server for it.
find_package(nlohmann_json 3 REQUIRED)
add_library(divsnav_daemon_control STATIC control_protocol.cpp control_server.cpp)
target_include_directories(divsnav_daemon_control PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_control PUBLIC nlohmann_json::nlohmann_json
                      PRIVATE divsnav_daemon_paths divsnav_warnings)
