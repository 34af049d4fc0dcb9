# Needs the detector's parameter struct; skipped until that library exists.
if(TARGET tvp::detector)
  tvp_add_library(config
    SOURCES config.cpp
    PUBLIC_DEPS tvp::core tvp::geometry tvp::target tvp::detector tvp::output tvp::capture tvp::recording
    PRIVATE_DEPS PkgConfig::TOMLPLUSPLUS)
endif()
