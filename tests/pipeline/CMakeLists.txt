tvp_add_test(test_pipeline_units
  SOURCES test_telemetry_buffer.cpp test_smoother.cpp
  DEPS tvp::pipeline)
