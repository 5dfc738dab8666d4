# divsd on the robot (issue 12): its systemd units and the system files around it, installed
# by `cmake --install` under the prefix (units, sysusers.d, udev, modules-load.d, the example
# network, the docs) and into SYSCONFDIR (/etc with --prefix /usr). README "On the robot".
#
# The paths inside divsd.service (ExecStart=, Documentation=) are those of the prefix the
# install runs with (`cmake --install build --prefix /usr` as well as CMAKE_INSTALL_PREFIX), so
# the unit is written at install time; so is the configuration's directory, which follows
# GNUInstallDirs' rule (/etc for the prefix /usr, PREFIX/etc otherwise).
set(unit_in ${CMAKE_CURRENT_SOURCE_DIR}/divsd.service.in)
set(unit_out ${CMAKE_CURRENT_BINARY_DIR}/divsd.service)
set(config_in ${PROJECT_SOURCE_DIR}/config/divsd.toml)
install(CODE "
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(sysconfdir /etc)
  else()
    set(sysconfdir \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}\")
  endif()
  set(CMAKE_INSTALL_FULL_SBINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}\")
  set(CMAKE_INSTALL_FULL_DOCDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}\")
  configure_file(\"${unit_in}\" \"${unit_out}\" @ONLY)
  file(INSTALL \"${unit_out}\" \"${CMAKE_CURRENT_SOURCE_DIR}/divsd.socket\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\")
  # The configuration only when there is none yet: a reinstall never overwrites the robot's
  # own settings (the default stays in the examples).
  set(config \"\${sysconfdir}/divsd/divsd.toml\")
  if(EXISTS \"\$ENV{DESTDIR}\${config}\")
    message(STATUS \"Kept: \$ENV{DESTDIR}\${config} (the default: \${CMAKE_INSTALL_FULL_DOCDIR}/examples)\")
  else()
    file(INSTALL \"${config_in}\" DESTINATION \"\${sysconfdir}/divsd\")
  endif()")
install(FILES divsd.sysusers DESTINATION lib/sysusers.d RENAME divsd.conf)
install(FILES 60-divsd-gpio.rules DESTINATION lib/udev/rules.d)
install(FILES divsd-modules.conf DESTINATION lib/modules-load.d RENAME divsd.conf)
install(FILES 80-can0.network ${config_in} DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
