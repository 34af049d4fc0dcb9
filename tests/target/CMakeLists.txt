tvp_add_test(test_target SOURCES test_target.cpp DEPS tvp::target opencv_core)

if(TARGET tvp-target)
  tvp_add_test(test_tvp_target_cli SOURCES test_tvp_target_cli.cpp DEPS tvp::target opencv_imgcodecs)
  target_compile_definitions(test_tvp_target_cli PRIVATE TVP_TARGET_CLI="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-target>")
  add_dependencies(test_tvp_target_cli tvp-target)
endif()
