#pragma once

#include <stdexcept>

namespace tvp::config {

/// Thrown for every configuration problem; what() is one line a field engineer can act on.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tvp::config
