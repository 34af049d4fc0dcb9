# The flight-controller session (pure): MAVLink reader, time sync, UTC, stream requests,
# outputs. Its serial edge is src/serial, its thread the daemon's I/O thread.
tvp_add_library(fc SOURCES session.cpp PUBLIC_DEPS tvp::link tvp::output tvp::core)
