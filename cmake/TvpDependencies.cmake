# All third-party dependencies, from Debian 12 packages (tools/install-deps.sh).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)

# Debian ships GeographicLib's Find module, not a config package.
# (In the sysroot when cross-compiling; CMAKE_SYSROOT is empty natively.)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SYSROOT}/usr/share/cmake/geographiclib)
find_package(GeographicLib 2.1 REQUIRED)
if(NOT TARGET GeographicLib::GeographicLib)
  add_library(GeographicLib::GeographicLib INTERFACE IMPORTED)
  set_target_properties(GeographicLib::GeographicLib PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${GeographicLib_LIBRARIES}")
endif()

find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(LIBSYSTEMD IMPORTED_TARGET libsystemd)
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
# Video decoding/encoding of recordings (src/recording): FFmpeg's libraries directly, for
# the luma plane without colour conversion and the codecs' own threads; zstd for the
# search-region mode.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
endif()
if(TVP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
