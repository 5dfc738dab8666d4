# Gates on how the project is set up and built (label "setup"): what a brand-new Debian 12
# machine needs is in tools/debian-packages.txt, and a user's plain build keeps warnings as
# warnings while the project's own checks make them errors (tools/setup).
add_test(NAME setup_debian_packages
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/debian_packages_test.sh
          ${PROJECT_SOURCE_DIR}/tools/debian-packages.txt)
set_tests_properties(setup_debian_packages PROPERTIES LABELS setup TIMEOUT 120)

add_test(NAME setup_user_release_build_no_werror
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/user_build_test.sh ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/user-release)
set_tests_properties(setup_user_release_build_no_werror PROPERTIES LABELS setup TIMEOUT 300)
