install(FILES tvpd.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/tvp)

# tvpd under systemd: the unit and its user (sysusers.d). The unit names the installed
# binary, so it is written at install time with the prefix of that install (cmake
# --install --prefix P, or CPack's); the configuration is where tvpd.toml goes
# (CMAKE_INSTALL_FULL_SYSCONFDIR: /etc for the default prefix /usr).
set(TVP_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
    "Where the systemd unit is installed, relative to the prefix (or absolute)")
set(TVP_SYSUSERS_DIR "lib/sysusers.d" CACHE STRING
    "Where the sysusers.d file is installed, relative to the prefix (or absolute)")
install(CODE "
  function(_tvp_full out rel)
    if(IS_ABSOLUTE \"\${rel}\")
      set(\${out} \"\${rel}\" PARENT_SCOPE)
    else()
      set(\${out} \"\${CMAKE_INSTALL_PREFIX}/\${rel}\" PARENT_SCOPE)
    endif()
  endfunction()
  _tvp_full(TVP_UNIT_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(TVP_UNIT_SYSCONFDIR \"${CMAKE_INSTALL_FULL_SYSCONFDIR}\")
  _tvp_full(TVP_UNIT_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/tvpd.service.in\" \"${CMAKE_CURRENT_BINARY_DIR}/tvpd.service\" @ONLY)
")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tvpd.service DESTINATION ${TVP_SYSTEMD_UNIT_DIR})
install(FILES tvp.sysusers.conf DESTINATION ${TVP_SYSUSERS_DIR} RENAME tvp.conf)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/src/daemon/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME tvpd.md)
