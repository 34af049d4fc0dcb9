# Needs the detector's parameter struct; skipped until that library exists.
if(TARGET tvp::detector)
  # The documented defaults (config/tvpd.toml) built in, for the effective configuration.
  set(_tvp_default_toml ${PROJECT_SOURCE_DIR}/config/tvpd.toml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_tvp_default_toml})
  file(READ ${_tvp_default_toml} TVP_DEFAULT_TOML)
  configure_file(default_toml.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tvp_default_toml.hpp @ONLY)
  tvp_add_library(config
    SOURCES config.cpp
    PUBLIC_DEPS tvp::core tvp::geometry tvp::target tvp::detector tvp::output tvp::capture tvp::recording
    PRIVATE_DEPS PkgConfig::TOMLPLUSPLUS)
  target_include_directories(tvp_config PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endif()
