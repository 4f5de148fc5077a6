#include "hair/io/params_io.h"

#include <charconv>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hjson.h"

namespace hair::io {

using nlohmann::ordered_json;

namespace {
constexpr std::size_t kMaxParamsBytes = 16 * 1000 * 1000;
constexpr std::size_t kMaxParamsDepth = 64;
}  // namespace

std::string params_to_json(const Params& params) {
  ordered_json out = ordered_json::object();
  for (const ParamEntry& e : param_entries(params)) {
    std::visit([&](const auto& v) { out[std::string(e.key)] = v; }, e.value);
  }
  return out.dump(2) + "\n";
}

void apply_params_json(std::string_view json_text, const std::filesystem::path& source,
                       Params& params) {
  // Parameters are an object of values and lists of integers: a file far larger, or nested far
  // deeper, is not one, and parsing it whole would cost memory without bound (the JSON tree
  // takes some 25 bytes a byte of input).
  if (json_text.size() > kMaxParamsBytes) {
    throw IoError(source, "a parameter file of " +
                              byte_size(static_cast<double>(json_text.size())) +
                              "; parameter files hold settings and are at most " +
                              byte_size(kMaxParamsBytes));
  }
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(json_text.data()),
                                            json_text.size());
  if (const std::size_t at = hjson::deepest_open_offset(bytes, kMaxParamsDepth); at != 0) {
    throw IoError(source, "byte " + std::to_string(at) + ": arrays and maps nested deeper than " +
                              std::to_string(kMaxParamsDepth) + " levels");
  }
  ordered_json doc;
  try {
    doc = ordered_json::parse(json_text);
  } catch (const ordered_json::exception& e) {
    // (parse errors and numbers out of double's range, e.g. 1e309)
    throw IoError(source, describe_json_error(e.what()));
  }
  if (!doc.is_object()) throw IoError(source, "parameters must be one JSON object");
  for (const auto& [key, value] : doc.items()) {
    ParamValue v;
    if (value.is_boolean()) {
      v = value.get<bool>();
    } else if (value.is_number_integer()) {
      v = value.get<std::int64_t>();
    } else if (value.is_number_float()) {
      v = value.get<double>();
    } else if (value.is_string()) {
      v = value.get<std::string>();
    } else if (value.is_array()) {
      std::vector<std::int64_t> list;
      for (const auto& item : value) {
        if (!item.is_number_integer()) {
          throw ParamError(source.string() + ": parameter " + quote(key) + " must list integers");
        }
        list.push_back(item.get<std::int64_t>());
      }
      v = std::move(list);
    } else {
      throw ParamError(source.string() + ": parameter " + quote(key) +
                       " has an unsupported JSON type");
    }
    if (const std::string error = set_param(params, key, v); !error.empty()) {
      throw ParamError(source.string() + ": " + error);
    }
  }
}

void apply_params_file(const std::filesystem::path& path, Params& params) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  apply_params_json(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                    path, params);
}

namespace {

template <class T>
bool parse_whole(std::string_view s, T& r) {
  const auto res = std::from_chars(s.data(), s.data() + s.size(), r);
  return !s.empty() && res.ec == std::errc() && res.ptr == s.data() + s.size();
}

}  // namespace

void apply_param_override(std::string_view assignment, Params& params) {
  const std::string where = "--set " + one_line(assignment, 80) + ": ";
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ParamError("--set expects key=value, got " + quote(assignment));
  }
  const std::string key(assignment.substr(0, eq));
  const std::string_view text = assignment.substr(eq + 1);
  ParamKind kind = ParamKind::Choice;
  bool known = false;
  for (const ParamEntry& e : param_entries(params)) {
    if (e.key == key) {
      kind = e.kind;
      known = true;
    }
  }
  if (!known) throw ParamError(where + set_param(params, key, ParamValue(std::string(text))));
  ParamValue value;
  switch (kind) {
    case ParamKind::Bool:
      if (text == "true" || text == "1")
        value = true;
      else if (text == "false" || text == "0")
        value = false;
      else
        throw ParamError(where + "parameter '" + key + "' expects true or false, got " +
                         quote(text));
      break;
    case ParamKind::Int: {
      std::int64_t i = 0;
      if (!parse_whole(text, i))
        throw ParamError(where + "parameter '" + key + "' expects an integer, got " + quote(text));
      value = i;
      break;
    }
    case ParamKind::Real: {
      double d = 0.0;
      if (!parse_whole(text, d))
        throw ParamError(where + "parameter '" + key + "' expects a number, got " + quote(text));
      value = d;
      break;
    }
    case ParamKind::Choice:
      value = std::string(text);
      break;
    case ParamKind::IntList: {
      std::vector<std::int64_t> list;
      std::string_view rest = text;
      while (!rest.empty()) {
        const std::size_t comma = rest.find(',');
        const std::string_view item = rest.substr(0, comma);
        std::int64_t i = 0;
        if (!parse_whole(item, i))
          throw ParamError(where + "parameter '" + key +
                           "' expects comma-separated integers, got " + quote(text));
        list.push_back(i);
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
      }
      value = std::move(list);
      break;
    }
  }
  if (const std::string error = set_param(params, key, value); !error.empty()) {
    throw ParamError(where + error);
  }
}

Params load_params(const std::filesystem::path& file, std::span<const std::string> overrides) {
  // The defaults are in range, so after each step only what that step set can be out of range.
  Params params;
  if (!file.empty()) {
    apply_params_file(file, params);
    if (const std::string error = validate(params); !error.empty())
      throw ParamError(file.string() + ": " + error);
  }
  for (const std::string& assignment : overrides) {
    apply_param_override(assignment, params);
    if (const std::string error = validate(params); !error.empty()) {
      throw ParamError("--set " + assignment + ": " + error);
    }
  }
  return params;
}

}  // namespace hair::io
