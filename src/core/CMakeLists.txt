tvp_add_library(core SOURCES strings.cpp params.cpp rotation.cpp PUBLIC_DEPS Eigen3::Eigen)
