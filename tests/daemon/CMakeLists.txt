tvp_add_test(test_daemon_core SOURCES test_daemon_core.cpp DEPS tvp::daemon)

