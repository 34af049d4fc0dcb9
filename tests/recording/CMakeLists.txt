tvp_add_test(test_recording_files SOURCES test_files.cpp DEPS tvp::recording)
tvp_add_test(test_recording_dirs SOURCES test_recording.cpp DEPS tvp::recording opencv_core)
tvp_add_test(test_recording_output_files SOURCES test_output_files.cpp DEPS tvp::recording)
tvp_add_test(test_recording_modes SOURCES test_modes.cpp DEPS tvp::recording tvp::config opencv_imgproc tvp_test_alloc_counter)
