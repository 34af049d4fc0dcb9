# Hardware edge: termios serial port and the non-blocking writer thread.
tvp_add_library(serial
  SOURCES serial_port.cpp serial_writer.cpp
  PUBLIC_DEPS Threads::Threads)
