# Pure protocol code (no termios): NMEA 0183 and MAVLink 2 encoders/readers, FC time sync,
# the UTC time line. kernel_clock.cpp is its one OS call (a read of the kernel clock state).
include(TvpMavlink)
tvp_add_library(link
  SOURCES nmea.cpp mavlink.cpp time_sync.cpp stream_requester.cpp utc_time.cpp kernel_clock.cpp
  PUBLIC_DEPS tvp::core Eigen3::Eigen
  PRIVATE_DEPS tvp_mavlink_headers)
