tvp_add_test(test_config
  SOURCES test_config.cpp
  DEPS tvp::config opencv_core)
target_compile_definitions(test_config PRIVATE TVP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tvp_add_test(test_config_capture SOURCES test_capture_section.cpp DEPS tvp::config)
target_compile_definitions(test_config_capture PRIVATE TVP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tvp_add_test(test_config_daemon SOURCES test_daemon_sections.cpp DEPS tvp::config)
target_compile_definitions(test_config_daemon PRIVATE TVP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
