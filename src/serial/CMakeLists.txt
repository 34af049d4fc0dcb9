# Hardware edge: the termios serial port, one line as a non-blocking state machine driven by
# a poll loop (SerialLink), and that line on its own thread for tools (SerialWriter).
tvp_add_library(serial
  SOURCES serial_port.cpp serial_link.cpp serial_writer.cpp
  PUBLIC_DEPS Threads::Threads)
