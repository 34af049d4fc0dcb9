# Tests mirror src/: tests/<stage>/ holds the tests of src/<stage>/ (binaries
# test_<stage>[_<unit>]); tests/tools/ the command-line programs' (test_<program>_cli,
# test_<program>_e2e); tests/common/ what tests and bench/ share. Benchmarks and
# evaluation programs are in bench/.
include(GoogleTest)

# Tests that run one of our programs through the shell (std::system/popen) get its command
# as "${TVP_RUN_PREFIX}$<TARGET_FILE:prog>": empty natively, the emulator when
# cross-compiling (qemu-user does not follow execve into an aarch64 binary; the host shell
# starts the emulator instead).
set(TVP_RUN_PREFIX "")
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " TVP_RUN_PREFIX)
  string(APPEND TVP_RUN_PREFIX " ")
endif()

# tvp_add_test(<name> SOURCES ... DEPS ... [LABELS label]): one GoogleTest binary registered
# with CTest. One label only: gtest_discover_tests writes a list's elements as separate
# words, and set_tests_properties then keeps the first alone.
function(tvp_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  tvp_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

# Counts the binary's heap allocations (replaces global operator new); for the tests that
# prove a per-frame path allocation-free. An object library, so the replacement is always
# linked in, and its own translation unit, so that GCC does not inline the replaced
# operators into callers and misread new/free pairs as mismatched.
add_library(tvp_test_alloc_counter OBJECT common/alloc_counter.cpp)
target_include_directories(tvp_test_alloc_counter INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
tvp_target_warnings(tvp_test_alloc_counter)

# Header-only helpers shared by tests and bench/ (synth.hpp: synthetic detector frames).
add_library(tvp_test_common INTERFACE)
target_include_directories(tvp_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)

file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
