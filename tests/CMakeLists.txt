find_package(GTest REQUIRED)
include(GoogleTest)

# Every test directory that has a CMakeLists.txt joins the suite.
file(GLOB divsnav_test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
list(SORT divsnav_test_dirs)
foreach(dir IN LISTS divsnav_test_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir}
     AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
