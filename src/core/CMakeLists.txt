tvp_add_library(core SOURCES strings.cpp params.cpp PUBLIC_DEPS Eigen3::Eigen)
