tvp_add_library(target
  SOURCES target.cpp
  PUBLIC_DEPS tvp::core opencv_core)
