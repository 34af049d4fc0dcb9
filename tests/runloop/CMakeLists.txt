tvp_add_test(test_runloop SOURCES test_runloop.cpp DEPS tvp::runloop)
target_compile_definitions(test_runloop PRIVATE TVP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
