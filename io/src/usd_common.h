// Helpers shared by the USD reader and writer.
#pragma once

#include <charconv>
#include <string>

namespace hair::io::usd_detail {

/// Shortest text that reads back as `value` ("1", "2.5").
inline std::string number_text(double value) {
  char buffer[40];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, r.ptr);
}

}  // namespace hair::io::usd_detail
