tvp_add_library(pipeline
  SOURCES telemetry_buffer.cpp smoother.cpp
  PUBLIC_DEPS tvp::core tvp::geometry Eigen3::Eigen)
