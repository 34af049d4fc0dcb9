# All third-party dependencies, from Debian 12 packages (tools/install-deps.sh).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)

find_package(PkgConfig REQUIRED)

# GeographicLib: its own CMake package where it is installed from upstream (a source build,
# a board vendor's sysroot); Debian 12's libgeographiclib-dev ships no config package, only
# pkg-config's geographiclib.pc (and a Find module under a host path, not used).
find_package(GeographicLib 2.1 CONFIG QUIET)
if(NOT TARGET GeographicLib::GeographicLib)
  pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib>=2.1)
  add_library(GeographicLib::GeographicLib ALIAS PkgConfig::GEOGRAPHICLIB)
endif()

find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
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
