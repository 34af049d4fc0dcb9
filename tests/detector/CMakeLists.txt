tvp_add_test(test_detector SOURCES test_detector.cpp DEPS tvp::detector opencv_imgproc opencv_imgcodecs)

if(TVP_BUILD_BENCHMARKS)
  add_executable(bench_detector bench_detector.cpp)
  target_link_libraries(bench_detector PRIVATE tvp::detector opencv_imgproc benchmark::benchmark)
  tvp_target_warnings(bench_detector)
endif()
