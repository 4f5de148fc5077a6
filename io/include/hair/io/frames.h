/// \file
/// Frame sequences on the command line: path patterns with `$F` (no padding), `$F4` (zero
/// padded to 4 digits, any width 1-9) or `####` (padded to the number of #), and ranges
/// `A-B`, `A-BxS` or a single frame.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hair::io {

/// Whether `pattern` contains a frame token.
bool has_frame_token(std::string_view pattern);

/// Returns `pattern` with every frame token replaced by `frame` (negative frames keep their
/// sign before the padding: -0012).
std::string expand_frame_path(std::string_view pattern, int frame);

/// The `.pvd` collection beside a per-frame pattern: the pattern without its frame token (and
/// the '.' or '_' before it), e.g. out/groom.$F4.vtp -> out/groom.pvd.
std::filesystem::path collection_path_for(std::string_view pattern);

/// Parses "A", "A-B" or "A-BxS" (S > 0, B >= A; negative frames allowed as in "-5-10").
/// Throws std::invalid_argument with a message naming the text.
std::vector<int> parse_frame_range(std::string_view text);

/// `frames` (ascending) as runs of consecutive frames: "1-3, 7, 9-10".
std::string frame_list_text(const std::vector<int>& frames);

}  // namespace hair::io
