tvp_add_library(output SOURCES fix_outputs.cpp PUBLIC_DEPS tvp::link tvp::core)
