tvp_add_test(test_detector SOURCES test_detector.cpp DEPS tvp::detector opencv_imgproc opencv_imgcodecs)

if(TVP_BUILD_BENCHMARKS)
  add_executable(bench_detector bench_detector.cpp)
  target_link_libraries(bench_detector PRIVATE tvp::detector opencv_imgproc benchmark::benchmark)
  tvp_target_warnings(bench_detector)
endif()

# Evaluation of the bars on frames from the project's renderer (tvp::sim). The CTest
# variant is small; the full run is in src/detector/README.md.
if(TARGET tvp::sim)
  add_executable(eval_detector eval_detector.cpp)
  target_link_libraries(eval_detector PRIVATE tvp::detector tvp::sim tvp::geometry CLI11::CLI11)
  tvp_target_warnings(eval_detector)
  add_test(NAME eval_detector_fast
           COMMAND eval_detector --frames 60 --no-target-frames 30 --landing-frames 90 --check)
  set_tests_properties(eval_detector_fast PROPERTIES LABELS "eval" TIMEOUT 120)
endif()
