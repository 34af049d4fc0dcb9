# CPack pre-build script (cmake/TvpPackaging.cmake): every regular file the install()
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
