// Developer tool: prints the JSON structure of a Houdini file with long arrays abbreviated.
// Usage: hjson_dump FILE [max-items]
#include <cstdio>
#include <iostream>

#include "hair/io/file_util.h"
#include "hjson.h"
#include "scf.h"

using hair::io::hjson::Value;

static void dump(const Value& v, int depth, std::size_t max_items) {
  const std::string pad(depth * 2, ' ');
  if (v.is_array()) {
    const auto& a = v.as_array();
    std::cout << "[" << (a.empty() ? "]" : "\n");
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (i == max_items) {
        std::cout << pad << "  ... (" << a.size() << " items)\n";
        break;
      }
      std::cout << pad << "  ";
      dump(a[i], depth + 1, max_items);
    }
    if (!a.empty()) std::cout << pad << "]\n";
    return;
  }
  if (v.is_map()) {
    std::cout << "{\n";
    for (const auto& [k, x] : v.as_map()) {
      std::cout << pad << "  " << k << ": ";
      dump(x, depth + 1, max_items);
    }
    std::cout << pad << "}\n";
    return;
  }
  if (v.is_numbers()) {
    const auto& n = v.as_numbers();
    std::cout << "<numbers kind " << int(n.kind()) << " x" << n.size() << ":";
    for (std::size_t i = 0; i < n.size() && i < max_items; ++i) std::cout << " " << n.real(i);
    std::cout << ">\n";
    return;
  }
  if (v.is_string())
    std::cout << '"' << v.as_string() << "\"\n";
  else if (v.is_int())
    std::cout << v.as_int() << "\n";
  else if (v.is_real())
    std::cout << v.as_number() << "\n";
  else if (v.is_bool())
    std::cout << (v.as_bool() ? "true" : "false") << "\n";
  else
    std::cout << "null\n";
}

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  std::vector<std::uint8_t> bytes = hair::io::read_file_bytes(argv[1]);
  if (hair::io::scf::is_scf(bytes)) bytes = hair::io::scf::decompress(bytes);
  const Value root = hair::io::hjson::is_binary(bytes) ? hair::io::hjson::parse_binary(bytes)
                                                       : hair::io::hjson::parse_ascii(bytes);
  dump(root, 0, argc > 2 ? std::stoul(argv[2]) : 8);
}
