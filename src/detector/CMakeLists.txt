# The steps of README.md, one source each, behind the Detector façade (detector.cpp);
# detector_internal.hpp declares them for the façade and the unit tests.
tvp_add_library(detector
  SOURCES detector.cpp search.cpp segmentation.cpp refine.cpp templates.cpp homography.cpp verify.cpp choice.cpp
  PUBLIC_DEPS tvp::core tvp::target Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc)
