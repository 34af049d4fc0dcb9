tvp_add_test(test_pipeline_units
  SOURCES test_telemetry_buffer.cpp test_smoother.cpp test_evaluation.cpp
  DEPS tvp::pipeline)
tvp_add_test(test_pipeline
  SOURCES test_pipeline.cpp
  DEPS tvp::pipeline tvp::config tvp::sim tvp_test_alloc_counter)
