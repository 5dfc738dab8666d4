# Configuration files (issue 9): TOML tables read through the parameter descriptors
# (core::ParamInfo) with file:line errors and unknown-key detection, and written back as
# commented TOML. No threads, no devices; the daemon and the simulator both use it.
find_package(tomlplusplus QUIET)
add_library(divsnav_config STATIC
  diagnostics.cpp
  table_reader.cpp
  table_writer.cpp)
target_include_directories(divsnav_config PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_config PUBLIC divsnav_core PRIVATE divsnav_warnings)
# The public header takes toml::table: users compile toml++ with the same definitions.
if(TARGET tomlplusplus::tomlplusplus)
  target_link_libraries(divsnav_config PUBLIC tomlplusplus::tomlplusplus)
endif()
