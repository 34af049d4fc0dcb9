tvp_add_test(test_recording_files SOURCES test_files.cpp DEPS tvp::recording)
tvp_add_test(test_recording_dirs SOURCES test_recording.cpp DEPS tvp::recording opencv_core)
tvp_add_test(test_recording_output_files SOURCES test_output_files.cpp DEPS tvp::recording)
tvp_add_test(test_recording_modes SOURCES test_modes.cpp DEPS tvp::recording tvp::config opencv_imgproc tvp_test_alloc_counter)

# The region mode's replay-exactness through the real tvp-sim and tvp-replay (label e2e).
tvp_add_test(test_region_replay SOURCES test_region_replay.cpp DEPS tvp::recording LABELS e2e)
target_compile_definitions(test_region_replay PRIVATE
  TVP_SIM_EXE="$<TARGET_FILE:tvp-sim>"
  TVP_REPLAY_EXE="$<TARGET_FILE:tvp-replay>"
  TVP_REGION_E2E_DIR="${CMAKE_CURRENT_BINARY_DIR}/region-flights")
add_dependencies(test_region_replay tvp-sim tvp-replay)
