# Capture: the frame-source interface (pure: no OpenCV, no device headers) and one target per
# backend, so that a program links only the backends it uses (src/capture/README.md).
tvp_add_library(capture
  SOURCES luma.cpp timestamp.cpp log.cpp params.cpp handoff.cpp source.cpp
  PUBLIC_DEPS tvp::core Threads::Threads)

# V4L2 (Linux uAPI headers only).
include(CheckIncludeFileCXX)
check_include_file_cxx(linux/videodev2.h TVP_HAVE_VIDEODEV2)
if(TVP_HAVE_VIDEODEV2)
  tvp_add_library(capture_v4l2
    SOURCES v4l2/v4l2_device.cpp v4l2/v4l2_query.cpp
    PUBLIC_DEPS tvp::capture)
endif()

# libcamera: AUTO builds it when pkg-config finds libcamera (Debian 12: libcamera-dev 0.0.3).
set(TVP_LIBCAMERA AUTO CACHE STRING "Build the libcamera capture backend: AUTO, ON or OFF")
set_property(CACHE TVP_LIBCAMERA PROPERTY STRINGS AUTO ON OFF)
if(TVP_LIBCAMERA STREQUAL "ON" AND NOT LIBCAMERA_FOUND)
  message(FATAL_ERROR "TVP_LIBCAMERA=ON but pkg-config finds no libcamera (install libcamera-dev)")
endif()
if(NOT TVP_LIBCAMERA STREQUAL "OFF" AND LIBCAMERA_FOUND)
  tvp_add_library(capture_libcamera
    SOURCES libcamera/libcamera_device.cpp
    PUBLIC_DEPS tvp::capture
    PRIVATE_DEPS PkgConfig::LIBCAMERA)
  message(STATUS "capture: libcamera backend ${LIBCAMERA_VERSION}")
else()
  message(STATUS "capture: libcamera backend not built (TVP_LIBCAMERA=${TVP_LIBCAMERA})")
endif()

# Recordings and video files, through tvp::recording (OpenCV); its own target keeps the
# interface OpenCV-free.
tvp_add_library(capture_file
  SOURCES file/file_device.cpp
  PUBLIC_DEPS tvp::capture
  PRIVATE_DEPS tvp::recording opencv_core)

# open_source(): the one entry point that picks a backend from CaptureParams::source.
tvp_add_library(capture_open
  SOURCES open.cpp
  PUBLIC_DEPS tvp::capture)
foreach(backend v4l2 libcamera file)
  if(TARGET tvp::capture_${backend})
    string(TOUPPER ${backend} upper)
    target_link_libraries(tvp_capture_open PRIVATE tvp::capture_${backend})
    target_compile_definitions(tvp_capture_open PRIVATE TVP_CAPTURE_HAVE_${upper}=1)
  endif()
endforeach()
