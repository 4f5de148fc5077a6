/// \file
/// Parameters (SPEC §10) from and to JSON text and `--set key=value` strings.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "hair/params.h"

namespace hair::io {

/// Returns every parameter as one pretty-printed JSON object (keys in SPEC order).
std::string params_to_json(const Params& params);

/// Applies a JSON object's keys to `params`. Throws IoError naming `source` and the key on
/// malformed JSON, a non-object, an unknown key or a value of the wrong type.
void apply_params_json(std::string_view json_text, const std::filesystem::path& source,
                       Params& params);
/// Reads a JSON parameter file and applies it.
void apply_params_file(const std::filesystem::path& path, Params& params);

/// Applies one `key=value` override: strings unquoted, true/false, numbers, comma-separated
/// integer lists. Throws std::invalid_argument naming the key.
void apply_param_override(std::string_view assignment, Params& params);

}  // namespace hair::io
