# CPack pre-build script (cmake/TvpPackaging.cmake). Every regular file the install()
# rules put under /etc becomes a dpkg conffile (Debian policy 10.7.2), so an operator's
# edited /etc/tvp/tvpd.toml survives upgrades. Runs after the staging install, before the
# package is assembled.
file(GLOB_RECURSE _etc_files LIST_DIRECTORIES false RELATIVE "${CPACK_TEMPORARY_INSTALL_DIRECTORY}"
  "${CPACK_TEMPORARY_INSTALL_DIRECTORY}/etc/*")
if(_etc_files)
  list(SORT _etc_files)
  list(TRANSFORM _etc_files PREPEND "/")
  list(JOIN _etc_files "\n" _lines)
  set(_conffiles "${CPACK_TOPLEVEL_DIRECTORY}/conffiles")
  file(WRITE "${_conffiles}" "${_lines}\n")
  list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${_conffiles}")
endif()

# The maintainer script for what systemd needs (as dh_installsysusers and
# dh_installsystemd write it): the users of every sysusers.d entry exist before a unit
# runs as them, and systemd rereads its units. An install into another root (dpkg --root
# with --force-script-chrootless sets DPKG_ROOT: the CI's arm64 check) creates the users
# there and leaves the running systemd alone. Only at configure; a board without systemd
# gets a warning, not a failed install.
file(GLOB _sysusers LIST_DIRECTORIES false RELATIVE "${CPACK_TEMPORARY_INSTALL_DIRECTORY}"
  "${CPACK_TEMPORARY_INSTALL_DIRECTORY}/usr/lib/sysusers.d/*.conf")
file(GLOB _units LIST_DIRECTORIES false "${CPACK_TEMPORARY_INSTALL_DIRECTORY}/usr/lib/systemd/system/*")
if(_sysusers OR _units)
  set(_postinst "#!/bin/sh\nset -e\nif [ \"$1\" = configure ]; then\n")
  foreach(_f IN LISTS _sysusers)
    get_filename_component(_name "${_f}" NAME)
    string(APPEND _postinst
      "  if command -v systemd-sysusers >/dev/null 2>&1; then\n"
      "    systemd-sysusers \${DPKG_ROOT:+--root=\"\$DPKG_ROOT\"} ${_name}\n"
      "  else\n"
      "    echo \"tvp: systemd-sysusers not found; create the users of /${_f} by hand\" >&2\n"
      "  fi\n")
  endforeach()
  if(_units)
    string(APPEND _postinst "  if [ -z \"\${DPKG_ROOT:-}\" ] && [ -d /run/systemd/system ]; then systemctl daemon-reload; fi\n")
  endif()
  string(APPEND _postinst "fi\nexit 0\n")
  set(_postinst_file "${CPACK_TOPLEVEL_DIRECTORY}/postinst")
  file(WRITE "${_postinst_file}" "${_postinst}")
  file(CHMOD "${_postinst_file}" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
    WORLD_READ WORLD_EXECUTE)
  list(APPEND CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${_postinst_file}")
endif()
