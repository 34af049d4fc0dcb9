tvp_add_test(test_sim_renderer SOURCES test_renderer.cpp DEPS tvp::sim opencv_imgproc)
tvp_add_test(test_sim_flight SOURCES test_flight.cpp DEPS tvp::sim)
