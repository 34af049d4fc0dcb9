# The recording modes' evaluation (issue 13): self-contained, in its own folder.
add_subdirectory(recording)

# Cost and speed measurements of the detector (not tests: nothing here is registered with
# CTest). bench/measure-cost.sh runs them natively under callgrind and for aarch64 under
# qemu-aarch64 with the instruction-count plugin bench/insn_count.c (a host plugin the
# script builds with the host's compiler, also in a cross build).
#
# The synthetic benchmark frame comes from synth.hpp, which lives with the detector tests
# today (tests/detector) and may move here: both places are looked in.
find_path(TVP_BENCH_SYNTH_DIR synth.hpp
  PATHS ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tests/detector
  NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH)
if(NOT TARGET tvp::detector OR NOT TVP_BENCH_SYNTH_DIR)
  return()
endif()

add_executable(bench_detect_cost detect_cost.cpp)
target_include_directories(bench_detect_cost PRIVATE ${TVP_BENCH_SYNTH_DIR})
target_link_libraries(bench_detect_cost PRIVATE tvp::detector opencv_imgproc)
tvp_target_warnings(bench_detect_cost)

if(TARGET tvp::recording)
  add_executable(bench_detect_stream detect_stream.cpp)
  target_link_libraries(bench_detect_stream PRIVATE tvp::detector tvp::recording opencv_imgcodecs)
  tvp_target_warnings(bench_detect_stream)
endif()
