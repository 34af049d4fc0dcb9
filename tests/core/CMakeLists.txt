tvp_add_test(test_core_params SOURCES test_params.cpp DEPS tvp::core)
tvp_add_test(test_core_rotation SOURCES test_rotation.cpp DEPS tvp::core)
