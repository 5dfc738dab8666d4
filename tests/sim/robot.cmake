# Tests of the virtual robot, the scenarios and the closed loop (issue 3).
add_executable(test_sim_robot
  ${CMAKE_CURRENT_LIST_DIR}/test_robot.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_scenario.cpp)
target_link_libraries(test_sim_robot PRIVATE divsnav_sim_robot divsnav_warnings GTest::gtest_main)
target_compile_definitions(test_sim_robot PRIVATE
  DIVSNAV_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/config/scenarios")
gtest_discover_tests(test_sim_robot PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Each closed-loop case renders a few thousand frames: seconds each, 30 s budget each.
add_executable(test_sim_closed_loop ${CMAKE_CURRENT_LIST_DIR}/test_closed_loop.cpp)
target_link_libraries(test_sim_closed_loop PRIVATE divsnav_sim_robot divsnav_warnings
                      divsnav_test_scratch_dir GTest::gtest_main)
gtest_discover_tests(test_sim_closed_loop PROPERTIES LABELS sim TIMEOUT 60
                     DISCOVERY_TIMEOUT 60)

# divs-sim's command line: bad input is one line on stderr and exit status 2.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.toml "[world]\npreset = \"corridor\"\nspeed = 3\n")
add_test(NAME divs_sim.bad_scenario_exits_2
  COMMAND sh -c "\"$0\" run \"$1\" --out \"$2\" 2>\"$2.err\"; s=$?; cat \"$2.err\"; test $s -eq 2 && grep -q 'bad_scenario.toml:3: unknown key world.speed' \"$2.err\" && test $(wc -l < \"$2.err\") -eq 1"
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.toml
          ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario_out)
add_test(NAME divs_sim.missing_scenario_exits_2
  COMMAND sh -c "\"$0\" run /nonexistent.toml --out \"$1\"; test $? -eq 2"
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/missing_out)
add_test(NAME divs_sim.bad_option_exits_2
  COMMAND sh -c "\"$0\" run \"$1\" --out \"$2\" --mode sideways; test $? -eq 2"
          $<TARGET_FILE:divs-sim> ${PROJECT_SOURCE_DIR}/config/scenarios/corridor_demo.toml
          ${CMAKE_CURRENT_BINARY_DIR}/bad_option_out)
add_test(NAME divs_sim.bad_seeds_exit_2
  COMMAND sh -c "\"$0\" sweep --out \"$1\" --seeds 1,two 2>/dev/null; test $? -eq 2 && test ! -e \"$1\""
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/bad_seeds_out)
add_test(NAME divs_sim.bad_modes_exit_2
  COMMAND sh -c "\"$0\" sweep --out \"$1\" --modes paper,fast 2>\"$1.err\"; s=$?; test $s -eq 2 && test ! -e \"$1\" && grep -q \"not 'fast'\" \"$1.err\""
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/bad_modes_out)
add_test(NAME divs_sim.bad_conditions_exit_2
  COMMAND sh -c "\"$0\" sweep --out \"$1\" --conditions nominal,foggy 2>\"$1.err\"; s=$?; cat \"$1.err\"; test $s -eq 2 && test ! -e \"$1\" && grep -q \"not 'foggy'\" \"$1.err\" && test $(wc -l < \"$1.err\") -eq 1"
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/bad_conditions_out)
# --conditions: one sweep per condition into OUT/<condition>/, and OUT/summary.md with one table
# per condition under its targets (a 2 m route, open loop only, to keep it short).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/sweep_short.toml "[route]\nlength_m = 2.0\n")
add_test(NAME divs_sim.sweep_conditions_writes_a_table_per_condition
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sweep --out \"$1\" --base \"$2\" --jobs 1 --seeds 3 --modes open_loop --conditions nominal,wheel_difference 2>/dev/null && cat \"$1/summary.md\" && grep -q '^## nominal (as taught): every case within 0.05 m and 1 deg' \"$1/summary.md\" && grep -q '^## wheel_difference (1 % left/right radius difference): every case within 0.10 m and 2 deg' \"$1/summary.md\" && test $(grep -c '^| 3 |' \"$1/summary.md\") -eq 2 && test $(wc -l < \"$1/wheel_difference/seed-3/sweep.csv\") -eq 25 && grep -q 'Condition wheel_difference' \"$1/wheel_difference/seed-3/sweep.md\" && ! cmp -s \"$1/nominal/seed-3/sweep.csv\" \"$1/wheel_difference/seed-3/sweep.csv\""
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/sweep_conditions_out
          ${CMAKE_CURRENT_BINARY_DIR}/sweep_short.toml)
# Under a condition the summary also counts the continuous cases within half its targets on
# both errors (noise: 0.05 m and 1 deg), beside those within them: the counts sweep.csv's rows
# give (read with awk here). On this 4 m route the two differ (24 met, 18 within half: the
# lateral starts are still closing their last few centimetres).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/sweep_4m.toml "[route]\nlength_m = 4.0\n")
add_test(NAME divs_sim.sweep_counts_cases_within_half_the_targets
  COMMAND sh -c "rm -rf \"$1\" && \"$0\" sweep --out \"$1\" --base \"$2\" --jobs 2 --seeds 3 --modes continuous --conditions noise 2>/dev/null && cat \"$1/summary.md\" && grep -q 'continuous: within half the targets' \"$1/summary.md\" && csv=\"$1/noise/seed-3/sweep.csv\" && met=$(awk -F, '$2 == \"continuous\" && $13 == 1 { n++ } END { print n + 0 }' \"$csv\") && half=$(awk -F, '$2 == \"continuous\" && $5 == 1 && ($6 < 0 ? -$6 : $6) <= 0.05 && ($7 < 0 ? -$7 : $7) <= 1.0 { n++ } END { print n + 0 }' \"$csv\") && echo \"from sweep.csv: $met met, $half within half\" && test $half -lt $met && grep -q \"^| 3 | - | $met of 24 | $half of 24 |\" \"$1/summary.md\""
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/sweep_within_half_out
          ${CMAKE_CURRENT_BINARY_DIR}/sweep_4m.toml)
set_tests_properties(divs_sim.bad_conditions_exit_2
                     divs_sim.sweep_conditions_writes_a_table_per_condition
                     divs_sim.sweep_counts_cases_within_half_the_targets PROPERTIES LABELS sim
                     TIMEOUT 300)
# A control key the scenario must take from [camera] is refused with its line.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/camera_in_control.toml "[control]\nmode = \"continuous\"\ncamera_height = 0.3\n")
add_test(NAME divs_sim.camera_key_in_control_exits_2
  COMMAND sh -c "\"$0\" run \"$1\" --out \"$2\" 2>\"$2.err\"; s=$?; cat \"$2.err\"; test $s -eq 2 && grep -q 'camera_in_control.toml:3: control.camera_height comes from the' \"$2.err\""
          $<TARGET_FILE:divs-sim> ${CMAKE_CURRENT_BINARY_DIR}/camera_in_control.toml
          ${CMAKE_CURRENT_BINARY_DIR}/camera_in_control_out)
# An output that cannot be replaced (a directory named likelihood.svg, the last file a run
# writes): one line with the path and the reason, exit 2, and no temporary file left behind.
add_test(NAME divs_sim.unwritable_output_exits_2
  COMMAND sh -c "rm -rf \"$2\" && mkdir -p \"$2/likelihood.svg\" && { \"$0\" run \"$1\" --out \"$2\" >/dev/null 2>\"$2.err\"; s=$?; cat \"$2.err\"; test $s -eq 2 && test $(wc -l < \"$2.err\") -eq 1 && grep -q 'likelihood.svg: .*Is a directory' \"$2.err\" && test -z \"$(find \"$2\" -name '*.tmp.*')\"; }"
          $<TARGET_FILE:divs-sim> ${PROJECT_SOURCE_DIR}/config/scenarios/corridor_demo.toml
          ${CMAKE_CURRENT_BINARY_DIR}/unwritable_output_out)
# divs-sim run writes log.mcap, the flight log divsd writes plus the ground truth; the
# independent reader (@mcap/core, tests/log/check_flight_log.cjs) opens it.
find_program(DIVSNAV_NODE_FOR_SIM NAMES node nodejs)
if(NOT DIVSNAV_NODE_FOR_SIM)
  set(DIVSNAV_NODE_FOR_SIM node)
endif()
add_test(NAME divs_sim.log_mcap_opens_in_the_independent_reader
  COMMAND sh -c "rm -rf \"$2\" && \"$0\" run \"$1\" --out \"$2\" >/dev/null && \"$3\" \"$4\" \"$5\" \"$2/log.mcap\" > \"$2/check.json\"; s=$?; cat \"$2/check.json\"; test $s -eq 0 && for t in /odometry /divs/drift_estimate /divs/change_vector /divs/shift_vector /camera/thumbnail /divs/change_image /control/velocity_command /control/wheel_setpoint /daemon/mode /daemon/route /sim/ground_truth; do grep -q \"\\\"$t\\\":[1-9]\" \"$2/check.json\" || { echo \"no messages on $t\"; exit 1; }; done && test -z \"$(find \"$2\" -name '*.tmp.*')\""
          $<TARGET_FILE:divs-sim> ${PROJECT_SOURCE_DIR}/tests/daemon/scenarios/short_corridor.toml
          ${CMAKE_CURRENT_BINARY_DIR}/log_mcap_out ${DIVSNAV_NODE_FOR_SIM}
          ${PROJECT_SOURCE_DIR}/tests/log/check_flight_log.cjs ${CMAKE_BINARY_DIR}/node)
set_tests_properties(divs_sim.log_mcap_opens_in_the_independent_reader PROPERTIES LABELS sim
                     TIMEOUT 300)
set_tests_properties(divs_sim.bad_scenario_exits_2 divs_sim.missing_scenario_exits_2
                     divs_sim.bad_option_exits_2 divs_sim.bad_seeds_exit_2 divs_sim.bad_modes_exit_2
                     divs_sim.camera_key_in_control_exits_2 divs_sim.unwritable_output_exits_2
                     PROPERTIES LABELS sim)

# Simulated clock and teach button (no renderer, no OpenCV).
add_executable(test_sim_devices ${CMAKE_CURRENT_LIST_DIR}/test_sim_devices.cpp)
target_link_libraries(test_sim_devices PRIVATE divsnav_sim_devices divsnav_hw_clock
                      divsnav_warnings GTest::gtest_main)
gtest_discover_tests(test_sim_devices PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# Bends, a self-crossing loop and visual correspondence under wheel error (issue 13): the
# scenario files themselves at 640 × 480, a few seconds each.
add_executable(test_sim_closed_loop_curves ${CMAKE_CURRENT_LIST_DIR}/test_closed_loop_curves.cpp)
target_link_libraries(test_sim_closed_loop_curves PRIVATE divsnav_sim_robot divsnav_warnings
                      GTest::gtest_main)
target_compile_definitions(test_sim_closed_loop_curves PRIVATE
  DIVSNAV_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/config/scenarios")
gtest_discover_tests(test_sim_closed_loop_curves PROPERTIES LABELS sim TIMEOUT 120
                     DISCOVERY_TIMEOUT 60)
