# The run loop shared by tvpd and tvp-replay (pure: no clock, no threads, no devices).
tvp_add_library(runloop
  SOURCES run_loop.cpp playback.cpp
  PUBLIC_DEPS tvp::pipeline tvp::recording tvp::config opencv_core)
