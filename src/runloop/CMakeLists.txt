# The run loop shared by tvpd and tvp-replay (pure: no clock, no threads, no devices).
if(TARGET tvp::pipeline AND TARGET tvp::recording)
  tvp_add_library(runloop
    SOURCES run_loop.cpp playback.cpp
    PUBLIC_DEPS tvp::pipeline tvp::recording tvp::config opencv_core)
endif()
