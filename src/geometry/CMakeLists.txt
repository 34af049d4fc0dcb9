tvp_add_library(geometry
  SOURCES camera.cpp attitude.cpp locate.cpp geodesy.cpp uncertainty.cpp
  PUBLIC_DEPS tvp::core Eigen3::Eigen
  PRIVATE_DEPS GeographicLib::GeographicLib opencv_core)
