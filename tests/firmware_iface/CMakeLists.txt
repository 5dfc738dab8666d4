# Tests of firmware_iface/: the C header (also compiled as strict C99), its agreement with the
# DBC, and the firmware model. All host-only and fast (well under a second in total).
add_library(divsnav_test_dbc STATIC dbc_reader.cpp)
target_include_directories(divsnav_test_dbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(divsnav_test_dbc PRIVATE divsnav_warnings)

add_executable(divsnav_firmware_iface_test
  can_protocol_test.cpp dbc_agreement_test.cpp firmware_model_test.cpp)
target_link_libraries(divsnav_firmware_iface_test PRIVATE
  divsnav_firmware_model divsnav_can_protocol divsnav_test_dbc divsnav_warnings GTest::gtest_main)
target_compile_definitions(divsnav_firmware_iface_test PRIVATE
  DIVSNAV_CAN_DBC_PATH="${DIVSNAV_CAN_DBC}")
gtest_discover_tests(divsnav_firmware_iface_test PROPERTIES LABELS "firmware_iface")

# The header must stay plain C for the microcontroller: build it as C99 with pedantic errors
# (and its warnings as errors where the project's checks build, DIVSNAV_WERROR).
add_executable(divsnav_can_c_header_test c_header_test.c)
set_target_properties(divsnav_can_c_header_test PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(divsnav_can_c_header_test PRIVATE -Wall -Wextra -Wpedantic -Wconversion
  $<$<BOOL:${DIVSNAV_WERROR}>:-Werror> -pedantic-errors)
target_link_libraries(divsnav_can_c_header_test PRIVATE divsnav_can_protocol)
add_test(NAME firmware_iface.c_header COMMAND divsnav_can_c_header_test)
set_tests_properties(firmware_iface.c_header PROPERTIES LABELS "firmware_iface")

# divs-fwsim refuses a bad interface or argument with one line on stderr and exit status 2.
if(TARGET divs-fwsim)
  foreach(case IN ITEMS "--interface;nope0" "--node;99" "--bogus")
    string(MAKE_C_IDENTIFIER "${case}" case_name)
    add_test(NAME firmware_iface.fwsim_refuses${case_name}
             COMMAND sh -c "\"$0\" \"$@\" 2>\"$TMPDIR_FWSIM\" >/dev/null; rc=$?; n=$(wc -l <\"$TMPDIR_FWSIM\"); [ $rc -eq 2 ] && [ $n -eq 1 ]"
                     $<TARGET_FILE:divs-fwsim> ${case})
    set_tests_properties(firmware_iface.fwsim_refuses${case_name} PROPERTIES LABELS "firmware_iface"
      ENVIRONMENT "TMPDIR_FWSIM=${CMAKE_CURRENT_BINARY_DIR}/fwsim${case_name}.err")
  endforeach()
endif()
