# Programs that measure rather than test: benchmarks (bench_*, Google Benchmark),
# evaluation programs (eval_*: accuracy bars on rendered frames) and instruction counts
# (callgrind_*). Their results are in the stage READMEs; CTest runs only two small smoke
# variants, labelled bench and eval (left out of the sanitizer run, see CMakePresets.json).
if(TVP_BUILD_BENCHMARKS)
  add_executable(bench_detector bench_detector.cpp)
  target_link_libraries(bench_detector PRIVATE tvp::detector opencv_imgproc benchmark::benchmark tvp_test_common)
  tvp_target_warnings(bench_detector)
  add_test(NAME bench_detector_smoke
           COMMAND bench_detector --benchmark_filter=FullFrame/1920|Tracked/40 --benchmark_min_time=0.01)
  set_tests_properties(bench_detector_smoke PROPERTIES LABELS "bench")

  # AprilTag 3 comparison (Debian libapriltag-dev).
  find_library(TVP_APRILTAG_LIB apriltag)
  find_library(TVP_APRILTAG_UTILS_LIB apriltag-utils)
  find_path(TVP_APRILTAG_INCLUDE apriltag/apriltag.h)
  if(TVP_APRILTAG_LIB AND TVP_APRILTAG_UTILS_LIB AND TVP_APRILTAG_INCLUDE)
    add_executable(bench_apriltag bench_apriltag.cpp)
    target_include_directories(bench_apriltag SYSTEM PRIVATE ${TVP_APRILTAG_INCLUDE})
    target_link_libraries(bench_apriltag PRIVATE tvp::detector tvp::sim tvp::geometry opencv_imgproc
                          ${TVP_APRILTAG_LIB} ${TVP_APRILTAG_UTILS_LIB} benchmark::benchmark)
    tvp_target_warnings(bench_apriltag)
  endif()

  add_executable(bench_pipeline bench_pipeline.cpp)
  target_link_libraries(bench_pipeline PRIVATE tvp::pipeline tvp::config tvp::sim benchmark::benchmark)
  tvp_target_warnings(bench_pipeline)

  add_executable(bench_sim_render bench_sim_render.cpp)
  target_link_libraries(bench_sim_render PRIVATE tvp::sim benchmark::benchmark)
  tvp_target_warnings(bench_sim_render)
endif()

# Instruction count of one detect() under callgrind (valgrind's header; not a test).
find_path(TVP_CALLGRIND_INCLUDE valgrind/callgrind.h)
if(TVP_CALLGRIND_INCLUDE)
  add_executable(callgrind_detect callgrind_detect.cpp)
  target_include_directories(callgrind_detect SYSTEM PRIVATE ${TVP_CALLGRIND_INCLUDE})
  target_link_libraries(callgrind_detect PRIVATE tvp::detector opencv_imgproc tvp_test_common)
  tvp_target_warnings(callgrind_detect)
endif()

# The detector's bars on frames from the project's renderer (tvp::sim). The CTest variant
# is small; the full run is in src/detector/README.md.
add_executable(eval_detector eval_detector.cpp)
target_link_libraries(eval_detector PRIVATE tvp::detector tvp::sim tvp::geometry opencv_imgcodecs CLI11::CLI11)
tvp_target_warnings(eval_detector)
# Half-resolution camera (same 70° HFOV) to keep rendering within CTest's budget.
add_test(NAME eval_detector_fast
         COMMAND eval_detector --width-px 960 --height-px 540 --max-size-px 300
                 --frames 40 --no-target-frames 20 --landing-frames 90 --check)
set_tests_properties(eval_detector_fast PROPERTIES LABELS "slow;eval" TIMEOUT 180)

# The recording modes' evaluation (issue 13): self-contained, in its own folder.
add_subdirectory(recording)

# Cost and speed measurements of the detector (not tests: not registered with CTest).
# bench/measure-cost.sh runs them natively under callgrind and for aarch64 under
# qemu-aarch64 with the instruction-count plugin bench/insn_count.c (a host plugin the
# script builds with the host's compiler, also in a cross build).
add_executable(bench_detect_cost detect_cost.cpp)
target_link_libraries(bench_detect_cost PRIVATE tvp::detector opencv_imgproc tvp_test_common)
tvp_target_warnings(bench_detect_cost)

add_executable(bench_detect_stream detect_stream.cpp)
target_link_libraries(bench_detect_stream PRIVATE tvp::detector tvp::recording opencv_imgcodecs)
tvp_target_warnings(bench_detect_stream)
