tvp_add_test(serial_test SOURCES test_serial.cpp DEPS tvp::serial)
