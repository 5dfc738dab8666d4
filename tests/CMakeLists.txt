find_package(GTest REQUIRED)
include(GoogleTest)

# divsnav_add_kernel_test(): tests that run in the qemu guest against real kernel drivers.
include(${CMAKE_CURRENT_SOURCE_DIR}/kernel/kernel_test.cmake OPTIONAL)

# Every test directory that has a CMakeLists.txt joins the suite.
file(GLOB divsnav_test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
list(SORT divsnav_test_dirs)
foreach(dir IN LISTS divsnav_test_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir}
     AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
