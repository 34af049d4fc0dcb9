# Cross-compiling tvp for the board (HI3559-class SoC: Cortex-A73/A53, aarch64 Linux).
#
#   cmake --preset aarch64                      (CMakePresets.json; TVP_SYSROOT from the environment)
#   cmake -B build/a64 -G Ninja --toolchain cmake/toolchains/aarch64-linux-gnu.cmake \
#         -DTVP_SYSROOT=/path/to/sysroot
#
# Sysroot: TVP_SYSROOT (cache variable, else the environment variable of that name), a
# directory holding the target's /usr/include and libraries. Either the Debian 12 arm64
# sysroot that tools/make-sysroot.sh builds, or the sysroot of a board vendor's SDK (then
# also set TVP_CROSS_PREFIX to the SDK's compiler prefix and, if its libraries are not in
# the multiarch directories, TVP_LIBRARY_ARCHITECTURE to ""). Every dependency must be
# in that sysroot (find_package, find_library and pkg-config look only there); programs
# (python3 for mavgen, pkg-config itself) come from the host.
#
# Running target programs: CMAKE_CROSSCOMPILING_EMULATOR is qemu-aarch64 with the sysroot
# as its ELF interpreter prefix, so CTest, gtest_discover_tests and add_test(COMMAND
# <target>) run them under qemu-user (no binfmt_misc needed). TVP_EMULATOR="" turns it off
# (e.g. a build machine without qemu; then no tests can run).

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

# try_compile projects re-read this file; hand the settings on to them.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES
  TVP_SYSROOT TVP_CROSS_PREFIX TVP_LIBRARY_ARCHITECTURE TVP_EMULATOR TVP_AARCH64_FLAGS TVP_FP_CONTRACT)

if(NOT TVP_SYSROOT AND DEFINED ENV{TVP_SYSROOT})
  set(TVP_SYSROOT "$ENV{TVP_SYSROOT}")
endif()
if(NOT TVP_SYSROOT)
  message(FATAL_ERROR
    "aarch64 toolchain: set TVP_SYSROOT (cache or environment) to the target's sysroot, "
    "e.g. TVP_SYSROOT=$(tools/make-sysroot.sh) cmake --preset aarch64")
endif()
get_filename_component(TVP_SYSROOT "${TVP_SYSROOT}" ABSOLUTE)
if(NOT IS_DIRECTORY "${TVP_SYSROOT}/usr/include")
  message(FATAL_ERROR "aarch64 toolchain: TVP_SYSROOT=${TVP_SYSROOT} has no usr/include")
endif()
set(TVP_SYSROOT "${TVP_SYSROOT}" CACHE PATH "Target sysroot (tools/make-sysroot.sh or a vendor SDK)")

set(TVP_CROSS_PREFIX "aarch64-linux-gnu-" CACHE STRING
  "Cross compiler prefix (Debian: aarch64-linux-gnu-; a vendor SDK names its own)")
set(TVP_LIBRARY_ARCHITECTURE "aarch64-linux-gnu" CACHE STRING
  "Multiarch directory of the sysroot's libraries (usr/lib/<this>); empty for a flat /usr/lib")
# Tuning only (instruction scheduling for the board's big.LITTLE pair); the instruction
# set stays the Debian arm64 baseline (ARMv8.0-A with NEON), which both cores implement.
set(TVP_AARCH64_FLAGS "-mtune=cortex-a73.cortex-a53" CACHE STRING
  "Extra compiler flags for the board")

set(CMAKE_C_COMPILER "${TVP_CROSS_PREFIX}gcc")
set(CMAKE_CXX_COMPILER "${TVP_CROSS_PREFIX}g++")
set(CMAKE_SYSROOT "${TVP_SYSROOT}")
if(TVP_LIBRARY_ARCHITECTURE)
  set(CMAKE_LIBRARY_ARCHITECTURE "${TVP_LIBRARY_ARCHITECTURE}")
endif()
# Floating-point contraction: GCC fuses a*b+c into one FMA instruction by default in
# C++ on aarch64 (-ffp-contract=fast); x86-64's baseline has no FMA, so the two builds
# round differently: fixes.csv differed in the 7th decimal of yaw_deg and mavlink.bin
# in the float fields on the first replayed flight. With "off" the aarch64 build's
# fixes.csv, nmea.txt and mavlink.bin are byte-identical to x86-64's on the flights
# tools/ci-aarch64.sh replays, so the golden streams check the board's binary exactly
# and any difference is a bug, not rounding. Cost on the detector: README "Cost per
# frame" (fast: contracted).
set(TVP_FP_CONTRACT "off" CACHE STRING "-ffp-contract= for the board build (off: same rounding as x86-64)")
set_property(CACHE TVP_FP_CONTRACT PROPERTY STRINGS off fast)
# -Wno-psabi: GCC notes that std::pair argument passing changed in GCC 10.1 on aarch64;
# everything here is built by one compiler, so the note is noise (and fails nothing).
set(CMAKE_C_FLAGS_INIT "${TVP_AARCH64_FLAGS} -ffp-contract=${TVP_FP_CONTRACT} -Wno-psabi")
set(CMAKE_CXX_FLAGS_INIT "${TVP_AARCH64_FLAGS} -ffp-contract=${TVP_FP_CONTRACT} -Wno-psabi")

# Headers, libraries and CMake packages only from the sysroot; programs from the host
# (mavgen's python, pkg-config, the code generators run at build time).
set(CMAKE_FIND_ROOT_PATH "${TVP_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config (FindPkgConfig) reads only the sysroot's .pc files and prefixes their paths.
set(_tvp_pc_dirs "${TVP_SYSROOT}/usr/share/pkgconfig" "${TVP_SYSROOT}/usr/lib/pkgconfig")
if(TVP_LIBRARY_ARCHITECTURE)
  list(PREPEND _tvp_pc_dirs "${TVP_SYSROOT}/usr/lib/${TVP_LIBRARY_ARCHITECTURE}/pkgconfig")
endif()
string(REPLACE ";" ":" _tvp_pc_dirs "${_tvp_pc_dirs}")
set(ENV{PKG_CONFIG_LIBDIR} "${_tvp_pc_dirs}")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${TVP_SYSROOT}")
unset(ENV{PKG_CONFIG_PATH})

if(NOT DEFINED TVP_EMULATOR)
  find_program(TVP_QEMU_AARCH64 qemu-aarch64)
  if(TVP_QEMU_AARCH64)
    set(TVP_EMULATOR "${TVP_QEMU_AARCH64};-L;${TVP_SYSROOT}")
  else()
    set(TVP_EMULATOR "")
  endif()
endif()
set(TVP_EMULATOR "${TVP_EMULATOR}" CACHE STRING
  "Runs target programs on the build machine (list; empty: none, tests cannot run)")
if(TVP_EMULATOR)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${TVP_EMULATOR}")
endif()
