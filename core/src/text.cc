#include "hair/text.h"

#include <cstdio>

namespace hair {

namespace {

bool printable(unsigned char c) { return c >= 0x20 && c <= 0x7e; }

void append_escaped(std::string& out, unsigned char c) {
  char buf[5];
  std::snprintf(buf, sizeof(buf), "\\x%02x", c);
  out += buf;
}

}  // namespace

std::string quote(std::string_view text, std::size_t max_chars) {
  std::string out = "'";
  std::size_t shown = 0;
  for (const char ch : text) {
    if (shown == max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\'' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (printable(c)) {
      out += ch;
    } else {
      append_escaped(out, c);
    }
    ++shown;
  }
  return out + "'";
}

std::string one_line(std::string_view text, std::size_t max_chars) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (printable(c))
      out += ch;
    else
      append_escaped(out, c);
  }
  if (out.size() <= max_chars || max_chars < 20) return out;
  const std::string_view cut = " ... ";
  const std::size_t keep = max_chars - cut.size();
  const std::size_t head = keep / 2;
  return out.substr(0, head) + std::string(cut) + out.substr(out.size() - (keep - head));
}

std::string out_of_memory(std::string_view doing) {
  return "out of memory " + std::string(doing) +
         "; the machine, or a limit such as ulimit -v, leaves too little";
}

std::string byte_size(double bytes) {
  if (bytes < 1000.0) return std::to_string(static_cast<long long>(bytes)) + " bytes";
  const char* const units[] = {"kB", "MB", "GB", "TB"};
  int unit = 0;
  bytes /= 1000.0;
  while (bytes >= 999.95 && unit < 3) {
    bytes /= 1000.0;
    ++unit;
  }
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f %s", bytes, units[unit]);
  return buf;
}

}  // namespace hair
