# The DiVS method as a pure library: no threads, no I/O, no Linux headers, deterministic.
add_library(divsnav_core STATIC
  params.cpp
  frame_selector.cpp
  otsu.cpp
  box_downscale.cpp
  divs_stream.cpp
  shift_estimator.cpp
  shift_selector.cpp
  correspondence.cpp
  control_law.cpp
  drift_estimator.cpp
  ground_profile.cpp
  column_remap.cpp
  ground_lateral_estimator.cpp
  change_vector_codec.cpp
  drift_filter.cpp
  difference_kernels.cpp
  distance_scale.cpp)
target_include_directories(divsnav_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_core PRIVATE divsnav_warnings)
set_target_properties(divsnav_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The floor grid's projection loop is vectorised only when floating-point operations may be
# evaluated unconditionally: -fno-trapping-math (the project never enables FP exceptions; it
# changes no result, unlike -ffast-math).
set_source_files_properties(ground_profile.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
