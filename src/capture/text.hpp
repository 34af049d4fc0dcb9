#pragma once
// Building the one-line messages of the capture edge (not installed).

#include <string>
#include <string_view>

namespace tvp::capture::detail {

/// Appends item to a separated list: "a, b" + "c" → "a, b, c".
inline void append_item(std::string& list, std::string_view separator, std::string_view item) {
  if (!list.empty()) list += separator;
  list += item;
}

}  // namespace tvp::capture::detail
