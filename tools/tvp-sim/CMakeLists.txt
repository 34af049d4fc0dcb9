# Reads its camera/mount/target/survey through tvp::config.
tvp_add_executable(tvp-sim
  SOURCES main.cpp
  DEPS tvp_tool_common tvp::sim tvp::recording tvp::config tvp::pipeline tvp::runloop CLI11::CLI11 PkgConfig::TOMLPLUSPLUS opencv_core)
