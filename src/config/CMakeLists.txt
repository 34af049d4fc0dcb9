# The configuration file: maps each TOML section onto its stage's parameter struct.
tvp_add_library(config
  SOURCES toml_section.cpp config.cpp
  PUBLIC_DEPS tvp::core tvp::geometry tvp::target tvp::detector tvp::pipeline tvp::output tvp::capture tvp::recording PkgConfig::TOMLPLUSPLUS)
