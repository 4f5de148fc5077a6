// Helpers shared by the USD reader and writer.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

#include "hair/attributes.h"

namespace hair::io::usd_detail {

/// Shortest text that reads back as `value` ("1", "2.5").
inline std::string number_text(double value) {
  char buffer[40];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, r.ptr);
}

/// Calls fn(T{}) with T the value type of `type` (float, double, int32, int64, string).
template <class Fn>
void dispatch_type(AttrType type, Fn&& fn) {
  switch (type) {
    case AttrType::Float32:
      fn(float{});
      break;
    case AttrType::Float64:
      fn(double{});
      break;
    case AttrType::Int32:
      fn(std::int32_t{});
      break;
    case AttrType::Int64:
      fn(std::int64_t{});
      break;
    case AttrType::String:
      fn(std::string{});
      break;
  }
}

/// Appends `name = value` lines of the stage metadata (one per line, 4 spaces in).
inline void append_metadata_line(std::string& out, const char* name, double value) {
  out += "    ";
  out += name;
  out += " = ";
  out += number_text(value);
  out += "\n";
}

}  // namespace hair::io::usd_detail
