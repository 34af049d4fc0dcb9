tvp_add_library(detector
  SOURCES detector.cpp
  PUBLIC_DEPS tvp::core tvp::target Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc)
