tvp_add_test(test_output SOURCES test_fix_outputs.cpp DEPS tvp::output tvp_test_fc_oracles)
