tvp_add_test(test_pipeline_units
  SOURCES test_telemetry_buffer.cpp test_smoother.cpp test_heading_filter.cpp test_height_filter.cpp test_evaluation.cpp
  DEPS tvp::pipeline)
if(TARGET tvp::sim AND TARGET tvp::config)
  tvp_add_test(test_pipeline
    SOURCES test_pipeline.cpp
    DEPS tvp::pipeline tvp::sim tvp_test_alloc_counter)
  if(TVP_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_pipeline.cpp)
    add_executable(bench_pipeline bench_pipeline.cpp)
    target_link_libraries(bench_pipeline PRIVATE tvp::pipeline tvp::sim benchmark::benchmark)
    tvp_target_warnings(bench_pipeline)
  endif()
endif()
