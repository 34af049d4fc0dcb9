tvp_add_test(test_fc_session SOURCES test_session.cpp DEPS tvp::fc tvp_test_fc_oracles)
