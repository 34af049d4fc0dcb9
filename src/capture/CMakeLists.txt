# Capture: the frame-source interface (pure: no OpenCV, no device headers) and one target per
# backend, so that a program links only the backends it uses (src/capture/README.md).
tvp_add_library(capture
  SOURCES luma.cpp timestamp.cpp log.cpp params.cpp handoff.cpp source.cpp
  PUBLIC_DEPS Threads::Threads)

# V4L2 (Linux uAPI headers only).
include(CheckIncludeFileCXX)
check_include_file_cxx(linux/videodev2.h TVP_HAVE_VIDEODEV2)
if(TVP_HAVE_VIDEODEV2)
  tvp_add_library(capture_v4l2
    SOURCES v4l2/v4l2_device.cpp v4l2/v4l2_query.cpp
    PUBLIC_DEPS tvp::capture)
endif()

# Recordings and video files, through tvp::recording (OpenCV); its own target keeps the
# interface OpenCV-free.
if(TARGET tvp::recording)
  tvp_add_library(capture_file
    SOURCES file/file_device.cpp
    PUBLIC_DEPS tvp::capture
    PRIVATE_DEPS tvp::recording opencv_core)
endif()

