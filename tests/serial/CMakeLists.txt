tvp_add_test(test_serial SOURCES test_serial.cpp DEPS tvp::serial)
