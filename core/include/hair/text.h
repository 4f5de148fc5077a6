/// \file
/// Text for one-line messages about bad input: whatever bytes a file holds, a message quotes a
/// short, printable excerpt of it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace hair {

/// `text` in single quotes for a message: at most `max_chars` characters of it, every byte
/// outside printable ASCII (and the quote and backslash) escaped as `\xNN` / `\'` / `\\`, a cut
/// marked with "..." before the closing quote.
std::string quote(std::string_view text, std::size_t max_chars = 40);

/// `text` with every byte outside printable ASCII written as `\xNN`, newlines included, so that
/// it stays one line; when longer than `max_chars`, its middle is replaced by " ... " so both
/// ends (where a message names its subject and its verdict) are kept.
std::string one_line(std::string_view text, std::size_t max_chars = 300);

/// The message for an allocation that failed while `doing` (e.g. "reading it (a 6.0 MB file)",
/// "cooking frame 12"): "out of memory <doing>; the machine, or a limit such as ulimit -v,
/// leaves too little".
std::string out_of_memory(std::string_view doing);

/// `bytes` for a message: "812 bytes", "6.0 MB", "1.2 GB" (powers of 1000).
std::string byte_size(double bytes);

}  // namespace hair
