if(TARGET tvp::config)
  tvp_add_library(pipeline
    SOURCES telemetry_buffer.cpp smoother.cpp heading_filter.cpp height_filter.cpp evaluation.cpp pipeline.cpp
            telemetry_floor.cpp
    PUBLIC_DEPS tvp::core tvp::geometry tvp::config tvp::detector tvp::target Eigen3::Eigen opencv_core)
else()
  # Until the detector library exists: the pure parts only.
  tvp_add_library(pipeline
    SOURCES telemetry_buffer.cpp smoother.cpp heading_filter.cpp height_filter.cpp evaluation.cpp
    PUBLIC_DEPS tvp::core tvp::geometry Eigen3::Eigen)
endif()
