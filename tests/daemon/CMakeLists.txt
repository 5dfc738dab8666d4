# The daemon's parts.
add_executable(test_daemon test_daemon_paths.cpp)
target_link_libraries(test_daemon PRIVATE divsnav_daemon_paths divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_daemon PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# The route store: route files and the routes directory (real files in a temporary directory).
add_executable(test_route_store test_route_file.cpp test_route_store.cpp)
target_link_libraries(test_route_store PRIVATE divsnav_route_store divsnav_warnings
                      GTest::gtest_main)
gtest_discover_tests(test_route_store PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
target_compile_definitions(test_route_store PRIVATE
  DIVSNAV_ROUTE_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/route_file")
