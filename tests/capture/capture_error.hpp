#pragma once
// The one line an open throws, for the tests that check error messages.

#include <string>

#include "tvp/capture/frame_source.hpp"

namespace tvp::capture::testing {

/// Runs open(); returns CaptureError::what(), or "(opened)" when it did not throw.
template <typename Open>
std::string capture_error_of(Open&& open) {
  try {
    open();
  } catch (const CaptureError& e) {
    return e.what();
  }
  return "(opened)";
}

}  // namespace tvp::capture::testing
