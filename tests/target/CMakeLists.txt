tvp_add_test(test_target SOURCES test_target.cpp DEPS tvp::target opencv_core)
