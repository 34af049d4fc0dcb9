# Cameras first: list what a board offers, capture and measure, record.
if(TARGET tvp::capture_v4l2)  # V4L2 is the board's camera API; the libcamera backend is optional
  tvp_add_executable(tvp-capture
    SOURCES main.cpp
    DEPS tvp::capture_open tvp::capture_v4l2 tvp::config tvp::recording CLI11::CLI11 PkgConfig::TOMLPLUSPLUS
         opencv_core)
  if(TARGET tvp::capture_libcamera)
    target_link_libraries(tvp-capture PRIVATE tvp::capture_libcamera)
    target_compile_definitions(tvp-capture PRIVATE TVP_CAPTURE_HAVE_LIBCAMERA=1)
  endif()
endif()
