tvp_add_executable(tvp-target SOURCES main.cpp DEPS tvp::target tvp::detector tvp::recording opencv_imgcodecs CLI11::CLI11)
