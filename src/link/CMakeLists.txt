# Pure protocol code (no termios): NMEA 0183 and MAVLink 2 encoders/readers, FC time sync.
include(TvpMavlink)
tvp_add_library(link
  SOURCES nmea.cpp mavlink.cpp time_sync.cpp stream_requester.cpp
  PUBLIC_DEPS tvp::core Eigen3::Eigen
  PRIVATE_DEPS tvp_mavlink_headers)
