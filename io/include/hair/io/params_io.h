/// \file
/// Parameters (SPEC §10) from and to JSON text and `--set key=value` strings.
#pragma once

#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "hair/params.h"
#include "hair/text.h"

namespace hair::io {

/// Returns every parameter as one pretty-printed JSON object (keys in SPEC order).
std::string params_to_json(const Params& params);

/// A bad parameter (unknown key, wrong type, unknown choice, out of range), from a parameter file
/// or a `--set`: the same error whatever its source. `what()` names the source and the key:
/// "p.json: parameter 'max_guides' ..." or "--set max_guides=0: parameter 'max_guides' ...".
class ParamError : public std::invalid_argument {
 public:
  /// The message made one printable line of at most 300 characters (`one_line`).
  explicit ParamError(const std::string& message) : std::invalid_argument(one_line(message)) {}
};

/// Applies a JSON object's keys to `params`. Throws IoError naming `source` when the text is not
/// one JSON object, ParamError naming `source` and the key for a bad key or value.
void apply_params_json(std::string_view json_text, const std::filesystem::path& source,
                       Params& params);
/// Reads a JSON parameter file and applies it (IoError if it cannot be read).
void apply_params_file(const std::filesystem::path& path, Params& params);

/// Applies one `key=value` override: strings unquoted, true/false, numbers, comma-separated
/// integer lists. Throws ParamError naming the assignment and the key.
void apply_param_override(std::string_view assignment, Params& params);

/// The parameters of a run: the defaults, then `file` (if not empty), then each override in
/// turn. Each source is range-checked (SPEC §10) as it is applied, so an error names the source
/// that holds the bad value. Throws IoError / ParamError as above.
Params load_params(const std::filesystem::path& file, std::span<const std::string> overrides);

}  // namespace hair::io
