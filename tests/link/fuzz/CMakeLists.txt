# libFuzzer targets for the MAVLink and NMEA readers (TVP_BUILD_FUZZERS=ON, clang only).
# Run them with tests/link/fuzz/run-fuzzers.sh, which makes its own clang build directory.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TVP_BUILD_FUZZERS needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14); "
                      "use tests/link/fuzz/run-fuzzers.sh")
endif()
foreach(name fuzz_mavlink_reader fuzz_nmea_reader)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE tvp::link)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_executable(tvp_link_fuzz_seeds make_seeds.cpp)
target_link_libraries(tvp_link_fuzz_seeds PRIVATE tvp::link)
