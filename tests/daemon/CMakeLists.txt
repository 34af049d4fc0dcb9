tvp_add_test(test_daemon_core SOURCES test_daemon_core.cpp DEPS tvp::daemon)

# The recorder on a small tmpfs that fills (mounts it: needs root, skips otherwise; host).
tvp_add_test(test_daemon_recorder_disk SOURCES test_recorder_disk.cpp DEPS tvp::daemon tvp::recording opencv_core LABELS host)
target_include_directories(test_daemon_recorder_disk PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
