tvp_add_library(sim
  SOURCES scene.cpp renderer.cpp flight.cpp
  PUBLIC_DEPS tvp::geometry tvp::target tvp::recording Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc Threads::Threads)
