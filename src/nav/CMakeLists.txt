# Navigation: teach recording and replay control on top of the core DiVS method. No I/O, no
# threads; the daemon and the simulator both run this library unchanged.
add_library(divsnav_nav STATIC
  nav_types.cpp
  nav_params.cpp
  wheel_odometry.cpp
  odometry_history.cpp
  route.cpp
  teach_recorder.cpp
  estimation_stage.cpp
  driving_stage.cpp
  replay_controller.cpp
  start_view.cpp)
target_include_directories(divsnav_nav PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_nav PUBLIC divsnav_core PRIVATE divsnav_warnings)
