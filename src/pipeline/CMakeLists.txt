tvp_add_library(pipeline
  SOURCES telemetry_buffer.cpp smoother.cpp evaluation.cpp params.cpp pipeline.cpp
  PUBLIC_DEPS tvp::core tvp::geometry tvp::detector tvp::target Eigen3::Eigen opencv_core)
