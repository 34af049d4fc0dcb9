# Debian packages (CPack DEB) of everything the install() rules install: `cpack -G DEB`
# in a build directory gives tvp_<version>_<arch>.deb, amd64 natively and arm64 from the
# aarch64 cross build. Nothing is listed here by name: programs installed by
# tvp_add_executable, systemd units and sysusers.d entries (under /usr/lib), and every file
# installed under /etc (marked as a conffile, so dpkg keeps the operator's edits) are
# packaged as they are added.
#
# Runtime dependencies are computed by dpkg-shlibdeps from the libraries the binaries
# link. In a cross build it reads the target sysroot: library search paths in the
# sysroot, the dpkg database tools/make-sysroot.sh writes there (DPKG_ADMINDIR), and
# DEB_HOST_ARCH so it uses the target's objdump and symbols files. A sysroot without a
# dpkg database (a vendor SDK's): configure with -DTVP_DEB_SHLIBDEPS=OFF, and the package
# states no dependencies (deploy by copying files, README "Running on the board").
include_guard(GLOBAL)

option(TVP_DEB_SHLIBDEPS "Compute the .deb's Depends with dpkg-shlibdeps" ON)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_tvp_deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_tvp_deb_arch amd64)
else()
  set(_tvp_deb_arch "${CMAKE_SYSTEM_PROCESSOR}")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tvp)
set(CPACK_PACKAGE_VENDOR "tvp project")
set(CPACK_PACKAGE_CONTACT "tvp maintainers <maintainers@users.noreply.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "vision positioning for tethered UAVs")
set(CPACK_PACKAGE_DESCRIPTION
  "tvp finds a cooperative target below a tethered UAV in every camera frame and,\n"
  "with the flight controller's attitude and barometric height, computes the UAV's\n"
  "position relative to the target and in WGS84. It sends the fix to the flight\n"
  "controller as NMEA 0183 (emulated GPS) and MAVLink 2.\n"
  "This package holds the replay, simulation, target and error-budget tools\n"
  "and the default configuration.")
string(REPLACE ";" "" CPACK_PACKAGE_DESCRIPTION "${CPACK_PACKAGE_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE "${_tvp_deb_arch}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.invalid/tvp")
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ${TVP_DEB_SHLIBDEPS})

# Debian's changelog and copyright files (lintian requires both).
set(_tvp_deb_doc "${CMAKE_BINARY_DIR}/deb-doc")
string(TIMESTAMP _tvp_deb_date "%a, %d %b %Y %H:%M:%S +0000" UTC)
file(WRITE "${_tvp_deb_doc}/changelog"
  "tvp (${PROJECT_VERSION}) unstable; urgency=medium\n\n"
  "  * Built from the tvp source tree.\n\n"
  " -- ${CPACK_PACKAGE_CONTACT}  ${_tvp_deb_date}\n")
file(ARCHIVE_CREATE OUTPUT "${_tvp_deb_doc}/changelog.gz" PATHS "${_tvp_deb_doc}/changelog"
  FORMAT raw COMPRESSION GZip COMPRESSION_LEVEL 9)
file(WRITE "${_tvp_deb_doc}/copyright"
  "Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/\n"
  "Upstream-Name: tvp\n\nFiles: *\nCopyright: 2026 the tvp authors\nLicense: proprietary\n"
  " All rights reserved by the tvp authors.\n")
install(FILES "${_tvp_deb_doc}/copyright" "${_tvp_deb_doc}/changelog.gz"
  DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/tvp)

if(CMAKE_CROSSCOMPILING AND TVP_DEB_SHLIBDEPS)
  set(_tvp_libdirs "${CMAKE_SYSROOT}/usr/lib" "${CMAKE_SYSROOT}/lib")
  if(CMAKE_LIBRARY_ARCHITECTURE)
    list(PREPEND _tvp_libdirs "${CMAKE_SYSROOT}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}"
                              "${CMAKE_SYSROOT}/lib/${CMAKE_LIBRARY_ARCHITECTURE}")
  endif()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS "${_tvp_libdirs}")
  set(TVP_DEB_ADMINDIR "${CMAKE_SYSROOT}/var/lib/dpkg")
  if(NOT EXISTS "${TVP_DEB_ADMINDIR}/status")
    message(WARNING "${TVP_DEB_ADMINDIR}/status missing: dpkg-shlibdeps cannot map the sysroot's "
                    "libraries to packages; use -DTVP_DEB_SHLIBDEPS=OFF for this sysroot")
  endif()
endif()

# Run by cpack: the environment dpkg-shlibdeps sees (cross case), and the conffiles.
set(CPACK_PROJECT_CONFIG_FILE "${CMAKE_BINARY_DIR}/TvpCPackProject.cmake")
file(WRITE "${CPACK_PROJECT_CONFIG_FILE}"
  "if(\"${CMAKE_CROSSCOMPILING}\" AND \"${TVP_DEB_SHLIBDEPS}\")\n"
  "  set(ENV{DPKG_ADMINDIR} \"${TVP_DEB_ADMINDIR}\")\n"
  "  set(ENV{DEB_HOST_ARCH} \"${_tvp_deb_arch}\")\n"
  "endif()\n")
set(CPACK_PRE_BUILD_SCRIPTS "${PROJECT_SOURCE_DIR}/cmake/TvpDebConffiles.cmake")

include(CPack)
