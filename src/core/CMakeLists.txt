tvp_add_library(core SOURCES strings.cpp PUBLIC_DEPS Eigen3::Eigen)
