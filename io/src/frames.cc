#include "hair/io/frames.h"

#include <charconv>
#include <cstdlib>
#include <stdexcept>

namespace hair::io {
namespace {

std::string padded(int frame, int width) {
  std::string digits = std::to_string(frame < 0 ? -static_cast<long long>(frame) : frame);
  if (static_cast<int>(digits.size()) < width) digits.insert(0, width - digits.size(), '0');
  return frame < 0 ? "-" + digits : digits;
}

/// Length of the token at `i` and its padding width, or 0 when none starts there.
std::size_t token_at(std::string_view s, std::size_t i, int& r_width) {
  if (s[i] == '#') {
    std::size_t j = i;
    while (j < s.size() && s[j] == '#') ++j;
    r_width = static_cast<int>(j - i);
    return j - i;
  }
  if (s[i] == '$' && i + 1 < s.size() && s[i + 1] == 'F') {
    if (i + 2 < s.size() && s[i + 2] >= '1' && s[i + 2] <= '9') {
      r_width = s[i + 2] - '0';
      return 3;
    }
    r_width = 0;
    return 2;
  }
  return 0;
}

int parse_int(std::string_view s, std::string_view whole) {
  int v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    throw std::invalid_argument("bad frame range '" + std::string(whole) +
                                "' (expected A, A-B or A-BxS)");
  }
  return v;
}

}  // namespace

bool has_frame_token(std::string_view pattern) {
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    int width = 0;
    if (token_at(pattern, i, width) > 0) return true;
  }
  return false;
}

std::string expand_frame_path(std::string_view pattern, int frame) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size();) {
    int width = 0;
    const std::size_t n = token_at(pattern, i, width);
    if (n > 0) {
      out += padded(frame, width);
      i += n;
    } else {
      out += pattern[i++];
    }
  }
  return out;
}

std::filesystem::path collection_path_for(std::string_view pattern) {
  const std::filesystem::path path{std::string(pattern)};
  const std::string name = path.filename().string();
  std::string stem;
  for (std::size_t i = 0; i < name.size(); ++i) {
    int width = 0;
    const std::size_t n = token_at(name, i, width);
    if (n == 0) continue;
    stem = name.substr(0, i);
    while (!stem.empty() && (stem.back() == '.' || stem.back() == '_')) stem.pop_back();
    return path.parent_path() / (stem + ".pvd");
  }
  return std::filesystem::path(path).replace_extension(".pvd");
}

std::vector<int> parse_frame_range(std::string_view text) {
  std::string_view body = text;
  int step = 1;
  if (const std::size_t x = body.find('x'); x != std::string_view::npos) {
    step = parse_int(body.substr(x + 1), text);
    body = body.substr(0, x);
    if (step <= 0)
      throw std::invalid_argument("frame step in '" + std::string(text) + "' must be > 0");
  }
  // The separating '-' is the first one after the first character (which may be a sign).
  const std::size_t dash = body.size() > 1 ? body.find('-', 1) : std::string_view::npos;
  const int first = parse_int(dash == std::string_view::npos ? body : body.substr(0, dash), text);
  const int last = dash == std::string_view::npos ? first : parse_int(body.substr(dash + 1), text);
  if (last < first) {
    throw std::invalid_argument("frame range '" + std::string(text) + "' ends before it starts");
  }
  if ((static_cast<long long>(last) - first) / step > 1000000) {
    throw std::invalid_argument("frame range '" + std::string(text) +
                                "' has over a million frames");
  }
  std::vector<int> frames;
  for (long long f = first; f <= last; f += step) frames.push_back(static_cast<int>(f));
  return frames;
}

std::string frame_list_text(const std::vector<int>& frames) {
  std::string text;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!text.empty()) text += ", ";
    text += std::to_string(frames[i]);
    if (j > i) text += "-" + std::to_string(frames[j]);
    i = j + 1;
  }
  return text;
}

}  // namespace hair::io
