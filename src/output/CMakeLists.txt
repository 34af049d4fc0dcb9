# Pure: the serial dependency is for serial::SerialConfig and baud_supported() only.
tvp_add_library(output SOURCES fix_outputs.cpp PUBLIC_DEPS tvp::link tvp::core tvp::serial)
