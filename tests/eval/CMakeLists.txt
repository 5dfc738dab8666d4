add_executable(test_divs_eval test_divs_eval.cpp)
target_link_libraries(test_divs_eval PRIVATE divsnav_eval divsnav_warnings divsnav_test_scratch_dir
                                             GTest::gtest_main)
target_compile_definitions(test_divs_eval PRIVATE DIVS_EVAL="$<TARGET_FILE:divs-eval>")
add_dependencies(test_divs_eval divs-eval)
gtest_discover_tests(test_divs_eval PROPERTIES LABELS eval DISCOVERY_TIMEOUT 60)
