tvp_add_executable(tvp-replay
  SOURCES main.cpp report.cpp plot.cpp annotate.cpp
  DEPS tvp_tool_common tvp::runloop tvp::pipeline tvp::recording tvp::config tvp::output CLI11::CLI11 nlohmann_json::nlohmann_json
       opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
