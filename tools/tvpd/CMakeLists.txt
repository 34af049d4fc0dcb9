tvp_add_executable(tvpd SOURCES main.cpp DEPS tvp::daemon CLI11::CLI11 opencv_core)
target_compile_definitions(tvpd PRIVATE TVP_VERSION="${PROJECT_VERSION}"
                                       TVP_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/tvp/tvpd.toml")
