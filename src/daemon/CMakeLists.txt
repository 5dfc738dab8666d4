# The daemon (divsd). So far: where it keeps what (DESIGN.md §4), pure and tested on its own.
add_library(divsnav_daemon_paths STATIC daemon_paths.cpp)
target_include_directories(divsnav_daemon_paths PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_paths PRIVATE divsnav_warnings)

# The daemon's real-time core: the threads' loops (capture, CAN receive, estimation, command),
# the safety stage and the handoffs between them. No configuration file, no socket, no disk.
find_package(Threads REQUIRED)
add_library(divsnav_daemon_core STATIC
  command_loop.cpp
  device_threads.cpp
  doorbell.cpp
  estimation_worker.cpp
  fault_monitor.cpp
  latency_histogram.cpp
  parallel_worker.cpp
  realtime.cpp)
target_include_directories(divsnav_daemon_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                                               PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_daemon_core
  PUBLIC divsnav_nav divsnav_pipeline divsnav_hw_drive_base divsnav_hw_clock divsnav_hw_status_led
         divsnav_flight_log
  PRIVATE divsnav_common divsnav_warnings Threads::Threads)

# Its configuration file (config/divsd.toml): parse, validate, print. Pure; no devices.
add_library(divsnav_daemon_config STATIC daemon_config.cpp)
target_include_directories(divsnav_daemon_config PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_config
  PUBLIC divsnav_config divsnav_core divsnav_nav
  PRIVATE divsnav_daemon_paths divsnav_warnings)

# The route store: route files (versioned binary, CRC-32C per block) and the routes directory
# with its atomic saves and the teach's checkpoint writer (issue 10, "Route store").
add_library(divsnav_route_store STATIC crc32c.cpp route_file.cpp route_store.cpp)
target_include_directories(divsnav_route_store PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_route_store PUBLIC divsnav_nav PRIVATE divsnav_daemon_paths
                      divsnav_warnings)

# The control socket (DESIGN.md §4 "divsd and divsctl"): the protocol shared by divsd and
# divsctl, and the daemon's server for it.
find_package(nlohmann_json 3 REQUIRED)
add_library(divsnav_daemon_control STATIC control_protocol.cpp control_server.cpp)
target_include_directories(divsnav_daemon_control PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_daemon_control PUBLIC nlohmann_json::nlohmann_json
                      PRIVATE divsnav_daemon_paths divsnav_warnings)

# divsd itself: the control thread (supervisor), the recorder, the threads' assembly, the main.
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
# divsd as a systemd service (issue 12): sd_notify, the watchdog's progress check, socket
# activation. No-ops without systemd.
add_library(divsnav_daemon_systemd STATIC progress_watchdog.cpp systemd_notifier.cpp)
target_include_directories(divsnav_daemon_systemd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_daemon_systemd PUBLIC PkgConfig::LIBSYSTEMD PRIVATE divsnav_warnings)
add_library(divsnav_daemon STATIC daemon.cpp flight_recorder.cpp route_recorder.cpp
                                  service_monitor.cpp supervisor.cpp)
target_include_directories(divsnav_daemon PUBLIC ${PROJECT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_daemon
  PUBLIC divsnav_daemon_core divsnav_daemon_paths divsnav_daemon_control divsnav_route_store
  PRIVATE divsnav_common divsnav_daemon_systemd divsnav_warnings spdlog::spdlog Threads::Threads)

if(TARGET divsnav_sim_live)
# divsd --sim: the live simulated robot as the daemon's devices.
add_library(divsnav_daemon_sim STATIC sim_robot_devices.cpp)
target_include_directories(divsnav_daemon_sim PUBLIC ${PROJECT_SOURCE_DIR}/include
                                              ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_daemon_sim PUBLIC divsnav_daemon divsnav_sim_live
                                         PRIVATE divsnav_warnings)

add_executable(divsd divsd_main.cpp)
# The version the flight log's metadata names.
target_compile_definitions(divsd PRIVATE DIVSNAV_VERSION="${PROJECT_VERSION}")
target_link_libraries(divsd PRIVATE divsnav_daemon divsnav_daemon_sim divsnav_daemon_config
  divsnav_hw_camera divsnav_hw_socketcan divsnav_hw_button divsnav_daemon_systemd divsnav_warnings CLI11::CLI11
  spdlog::spdlog PkgConfig::LIBSYSTEMD Threads::Threads)
install(TARGETS divsd RUNTIME DESTINATION sbin)
endif()
