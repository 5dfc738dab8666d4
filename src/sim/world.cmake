# The simulated world and its camera renderer (issue 3): presets, textures, ray caster.
# Pure computation (OpenCV only to load photographs for texture_dir); no threads, no devices.
add_library(divsnav_sim_world STATIC
  ${CMAKE_CURRENT_LIST_DIR}/camera_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/conditions.cpp
  ${CMAKE_CURRENT_LIST_DIR}/texture.cpp
  ${CMAKE_CURRENT_LIST_DIR}/world.cpp
  ${CMAKE_CURRENT_LIST_DIR}/renderer.cpp)
target_include_directories(divsnav_sim_world PUBLIC ${PROJECT_SOURCE_DIR}/include)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(divsnav_sim_world PRIVATE divsnav_warnings opencv_core opencv_imgproc
                                                opencv_imgcodecs)
set_target_properties(divsnav_sim_world PROPERTIES POSITION_INDEPENDENT_CODE ON)
