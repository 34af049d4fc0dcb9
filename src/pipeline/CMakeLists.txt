tvp_add_library(pipeline
  SOURCES telemetry_buffer.cpp smoother.cpp heading_filter.cpp height_filter.cpp evaluation.cpp params.cpp pipeline.cpp
          telemetry_floor.cpp
  PUBLIC_DEPS tvp::core tvp::geometry tvp::detector tvp::target Eigen3::Eigen opencv_core)
