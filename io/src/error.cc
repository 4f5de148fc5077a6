#include "hair/io/error.h"

namespace hair::io {

std::string describe_json_error(std::string_view what) {
  // nlohmann::json's messages: "[json.exception.<kind>.<id>] <text>", where a parse error's text
  // is "parse error at line L, column C: syntax error while parsing <context> - <what>[; last
  // read: '<bytes>'][; expected <tokens>]".
  std::string_view kind;
  if (what.starts_with("[json.exception.")) {
    const std::size_t close = what.find("] ");
    if (close != std::string_view::npos) {
      kind = what.substr(16, close - 16);
      what.remove_prefix(close + 2);
    }
  }
  if (kind == "out_of_range.406") {  // "number overflow parsing '<number>'"
    const std::size_t q = what.find('\'');
    const std::string_view number =
        q == std::string_view::npos ? what : what.substr(q + 1, what.size() - q - 2);
    return "a number out of range " + quote(number);
  }
  if (!kind.starts_with("parse_error")) return std::string(what);
  std::string where;
  if (what.starts_with("parse error at ")) {
    const std::size_t colon = what.find(": ");
    if (colon != std::string_view::npos) {
      where = std::string(what.substr(15, colon - 15)) + ": ";
      what.remove_prefix(colon + 2);
    }
  }
  if (const std::size_t dash = what.find(" - ");
      what.starts_with("syntax error while parsing") && dash != std::string_view::npos) {
    what.remove_prefix(dash + 3);
  }
  std::string text(what);
  if (const std::size_t last = text.find("; last read: '"); last != std::string::npos) {
    const std::size_t expected = text.rfind("; expected ");
    text.erase(last, expected != std::string::npos && expected > last ? expected - last
                                                                      : std::string::npos);
  }
  return "invalid JSON at " + where + text;
}

}  // namespace hair::io
