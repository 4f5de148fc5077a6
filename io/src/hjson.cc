#include "hjson.h"

#include "hair/io/error.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <unordered_map>

namespace hair::io::hjson {

static_assert(std::endian::native == std::endian::little,
              "the binary JSON reader and writer assume a little-endian machine");

// ---------------------------------------------------------------------------------------------
// Values

std::size_t Numbers::size() const {
  return std::visit([](const auto& v) { return v.size(); }, data);
}

double Numbers::real(std::size_t i) const {
  return std::visit([i](const auto& v) { return static_cast<double>(v[i]); }, data);
}

std::int64_t Numbers::integer(std::size_t i) const {
  return std::visit([i](const auto& v) { return static_cast<std::int64_t>(v[i]); }, data);
}

std::size_t Value::sequence_size() const {
  if (is_array()) return as_array().size();
  if (is_numbers()) return as_numbers().size();
  return 0;
}

const Value* Value::find(std::string_view key) const {
  if (is_map()) {
    for (const auto& [k, v] : as_map()) {
      if (k == key) return &v;
    }
    return nullptr;
  }
  if (is_array()) {
    const Array& a = as_array();
    for (std::size_t i = 0; i + 1 < a.size(); i += 2) {
      if (a[i].is_string() && a[i].as_string() == key) return &a[i + 1];
    }
  }
  return nullptr;
}

std::string_view Value::kind_name() const {
  switch (storage_.index()) {
    case 0:
      return "null";
    case 1:
      return "a boolean";
    case 2:
      return "an integer";
    case 3:
      return "a real number";
    case 4:
      return "a string";
    case 5:
      return "an array";
    case 6:
      return "a map";
    default:
      return "a numeric array";
  }
}

// ---------------------------------------------------------------------------------------------
// ASCII parsing through nlohmann's SAX interface

namespace {

constexpr std::size_t kMaxDepth = 256;

/// Builds Values from SAX events. An array holds its numbers packed (int64 while all are
/// integers, then double) for as long as it holds nothing else: 8 bytes a number instead of a
/// Value each, which is what a large .geo's point arrays cost while they are read.
class TreeBuilder : public nlohmann::json_sax<nlohmann::json> {
 public:
  bool null() override { return put(Value()); }
  bool boolean(bool v) override { return put(Value(v)); }
  bool number_integer(number_integer_t v) override { return put_int(std::int64_t{v}); }
  bool number_unsigned(number_unsigned_t v) override {
    if (v > static_cast<number_unsigned_t>(INT64_MAX)) return put_real(double(v));
    return put_int(static_cast<std::int64_t>(v));
  }
  bool number_float(number_float_t v, const string_t&) override { return put_real(double{v}); }
  bool string(string_t& v) override { return put(Value(std::move(v))); }
  bool binary(binary_t&) override { return false; }
  bool start_object(std::size_t) override {
    if (stack_.size() >= kMaxDepth) return too_deep();
    stack_.push_back(Frame{true});
    return true;
  }
  bool key(string_t& k) override {
    stack_.back().pending_key = std::move(k);
    return true;
  }
  bool end_object() override {
    Frame f = std::move(stack_.back());
    stack_.pop_back();
    return put(Value(std::move(f.map)));
  }
  bool start_array(std::size_t) override {
    if (stack_.size() >= kMaxDepth) return too_deep();
    stack_.push_back(Frame{false});
    return true;
  }
  bool end_array() override {
    Frame f = std::move(stack_.back());
    stack_.pop_back();
    if (f.array.empty() && f.packed_size() > 0) {
      Numbers n;
      if (f.all_int)
        n.data = std::move(f.ints);
      else
        n.data = std::move(f.reals);
      return put(Value(std::move(n)));
    }
    return put(Value(std::move(f.array)));
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    error_ = ParseError{position, io::describe_json_error(ex.what())};
    return false;
  }

  Value take_root() { return std::move(root_); }
  const std::optional<ParseError>& error() const { return error_; }
  bool too_deep_error() const { return too_deep_; }

 private:
  struct Frame {
    explicit Frame(bool a_map) : is_map(a_map) {}

    bool is_map;
    Array array;
    Map map;
    std::string pending_key;
    /// An array's numbers while it holds only numbers (then `array` is empty).
    std::vector<std::int64_t> ints;
    std::vector<double> reals;
    bool all_int = true;

    std::size_t packed_size() const { return all_int ? ints.size() : reals.size(); }
    /// The packed numbers as Values, once something else joins them.
    void unpack() {
      array.reserve(packed_size() + 1);
      if (all_int) {
        for (const std::int64_t v : ints) array.emplace_back(v);
      } else {
        for (const double v : reals) array.emplace_back(v);
      }
      ints = {};
      reals = {};
    }
  };

  bool put_int(std::int64_t v) {
    if (stack_.empty() || stack_.back().is_map || !stack_.back().array.empty())
      return put(Value(v));
    Frame& f = stack_.back();
    if (f.all_int)
      f.ints.push_back(v);
    else
      f.reals.push_back(static_cast<double>(v));
    return true;
  }
  bool put_real(double v) {
    if (stack_.empty() || stack_.back().is_map || !stack_.back().array.empty())
      return put(Value(v));
    Frame& f = stack_.back();
    if (f.all_int) {
      f.reals.assign(f.ints.begin(), f.ints.end());
      f.ints = {};
      f.all_int = false;
    }
    f.reals.push_back(v);
    return true;
  }

  bool too_deep() {
    // SAX events carry no position: parse_ascii finds the byte (deepest_open_offset).
    error_ = ParseError{0, "arrays and maps nested deeper than 256 levels"};
    too_deep_ = true;
    return false;
  }

  bool put(Value v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return true;
    }
    Frame& f = stack_.back();
    if (f.is_map) {
      f.map.emplace_back(std::move(f.pending_key), std::move(v));
    } else {
      if (f.array.empty() && f.packed_size() > 0) f.unpack();
      f.array.push_back(std::move(v));
    }
    return true;
  }

  std::vector<Frame> stack_;
  Value root_;
  std::optional<ParseError> error_;
  bool too_deep_ = false;
};

}  // namespace

std::size_t deepest_open_offset(std::span<const std::uint8_t> bytes, std::size_t depth) {
  std::size_t level = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const std::uint8_t c = bytes[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++level > depth) return i;
    } else if (c == ']' || c == '}') {
      if (level > 0) --level;
    }
  }
  return 0;
}

Value parse_ascii(std::span<const std::uint8_t> bytes) {
  TreeBuilder builder;
  const bool ok = nlohmann::json::sax_parse(bytes.begin(), bytes.end(), &builder);
  if (!ok) {
    if (builder.too_deep_error())
      throw ParseError{deepest_open_offset(bytes, kMaxDepth), builder.error()->message};
    if (builder.error()) throw *builder.error();
    throw ParseError{0, "invalid JSON"};
  }
  return builder.take_root();
}

// ---------------------------------------------------------------------------------------------
// Binary JSON

namespace {

enum Jid : std::uint8_t {
  kNull = 0x00,
  kMapBegin = 0x7b,
  kMapEnd = 0x7d,
  kArrayBegin = 0x5b,
  kArrayEnd = 0x5d,
  kBool = 0x10,
  kInt8 = 0x11,
  kInt16 = 0x12,
  kInt32 = 0x13,
  kInt64 = 0x14,
  kReal16 = 0x18,
  kReal32 = 0x19,
  kReal64 = 0x1a,
  kUint8 = 0x21,
  kUint16 = 0x22,
  kString = 0x27,
  kFalse = 0x30,
  kTrue = 0x31,
  kTokenDef = 0x2b,
  kTokenRef = 0x26,
  kTokenUndef = 0x2d,
  kUniformArray = 0x40,
  kMagic = 0x7f,
};

constexpr std::uint32_t kBinaryMagic = 0x624a534e;

float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = (h & 0x8000u) << 16;
  const std::uint32_t exponent = (h >> 10) & 0x1fu;
  std::uint32_t mantissa = h & 0x3ffu;
  std::uint32_t bits;
  if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400u) == 0);
      bits = sign | (static_cast<std::uint32_t>(127 - 15 - e) << 23) | ((mantissa & 0x3ffu) << 13);
    }
  } else if (exponent == 0x1f) {
    bits = sign | 0x7f800000u | (mantissa << 13);
  } else {
    bits = sign | ((exponent + 127 - 15) << 23) | (mantissa << 13);
  }
  return std::bit_cast<float>(bits);
}

class BinaryParser {
 public:
  explicit BinaryParser(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  Value parse_document() {
    if (bytes_.size() < 5 || bytes_[0] != kMagic) fail("missing binary JSON magic");
    pos_ = 1;
    const auto magic = read<std::uint32_t>();
    if (magic == __builtin_bswap32(kBinaryMagic)) fail("big-endian binary JSON is not supported");
    if (magic != kBinaryMagic) fail("bad binary JSON magic");
    Value root = parse_value(next_token(), 0);
    skip_directives_to_end();
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& message) const { throw ParseError{pos_, message}; }

  void need(std::size_t n) const {
    if (n > bytes_.size() - pos_) fail("unexpected end of data (file truncated?)");
  }

  template <class T>
  T read() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }

  std::uint64_t read_length() {
    const std::uint8_t b = read<std::uint8_t>();
    if (b < 0xf1) return b;
    switch (b) {
      case 0xf2:
        return read<std::uint16_t>();
      case 0xf4:
        return read<std::uint32_t>();
      case 0xf8: {
        const auto v = read<std::int64_t>();
        if (v < 0) fail("negative length");
        return static_cast<std::uint64_t>(v);
      }
      default:
        fail("bad length prefix 0x" + hex(b));
    }
  }

  static std::string hex(std::uint8_t b) {
    static const char* digits = "0123456789abcdef";
    return {digits[b >> 4], digits[b & 15]};
  }

  std::string read_string_body() {
    const std::uint64_t n = read_length();
    need(n);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }

  const std::string& token(std::uint64_t id) {
    const auto it = tokens_.find(id);
    if (it == tokens_.end()) fail("reference to undefined string token " + std::to_string(id));
    return it->second;
  }

  /// Reads the next token byte, handling token definitions in between.
  std::uint8_t next_token() {
    for (;;) {
      const std::uint8_t t = read<std::uint8_t>();
      if (t == kTokenDef) {
        const std::uint64_t id = read_length();
        tokens_[id] = read_string_body();
      } else if (t == kTokenUndef) {
        tokens_.erase(read_length());
      } else {
        return t;
      }
    }
  }

  void skip_directives_to_end() {
    while (pos_ < bytes_.size()) {
      const std::uint8_t t = bytes_[pos_];
      if (t != kTokenDef && t != kTokenUndef) fail("unexpected data after the document");
      next_token_or_end();
    }
  }

  void next_token_or_end() {
    const std::uint8_t t = read<std::uint8_t>();
    if (t == kTokenDef) {
      const std::uint64_t id = read_length();
      tokens_[id] = read_string_body();
    } else {
      tokens_.erase(read_length());
    }
  }

  std::string parse_key(std::uint8_t t) {
    if (t == kString) return read_string_body();
    if (t == kTokenRef) return token(read_length());
    fail("map key is not a string (token 0x" + hex(t) + ")");
  }

  Value parse_value(std::uint8_t t, std::size_t depth) {
    if (depth > kMaxDepth) fail("nesting deeper than 256 levels");
    switch (t) {
      case kNull:
        return Value();
      case kFalse:
        return Value(false);
      case kTrue:
        return Value(true);
      case kBool:
        return Value(read<std::uint8_t>() != 0);
      case kInt8:
        return Value(std::int64_t{read<std::int8_t>()});
      case kInt16:
        return Value(std::int64_t{read<std::int16_t>()});
      case kInt32:
        return Value(std::int64_t{read<std::int32_t>()});
      case kInt64:
        return Value(read<std::int64_t>());
      case kUint8:
        return Value(std::int64_t{read<std::uint8_t>()});
      case kUint16:
        return Value(std::int64_t{read<std::uint16_t>()});
      case kReal16:
        return Value(double{half_to_float(read<std::uint16_t>())});
      case kReal32:
        return Value(double{read<float>()});
      case kReal64:
        return Value(read<double>());
      case kString:
        return Value(read_string_body());
      case kTokenRef:
        return Value(std::string(token(read_length())));
      case kArrayBegin: {
        Array items;
        for (;;) {
          const std::uint8_t n = next_token();
          if (n == kArrayEnd) break;
          items.push_back(parse_value(n, depth + 1));
        }
        return Value(std::move(items));
      }
      case kMapBegin: {
        Map entries;
        for (;;) {
          const std::uint8_t n = next_token();
          if (n == kMapEnd) break;
          std::string k = parse_key(n);
          entries.emplace_back(std::move(k), parse_value(next_token(), depth + 1));
        }
        return Value(std::move(entries));
      }
      case kUniformArray:
        return parse_uniform();
      default:
        fail("unknown binary JSON token 0x" + hex(t));
    }
  }

  template <class Src, class Dst>
  Value packed(std::uint64_t n) {
    need(n * sizeof(Src));
    std::vector<Dst> out(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      Src v;
      std::memcpy(&v, bytes_.data() + pos_ + i * sizeof(Src), sizeof(Src));
      out[i] = static_cast<Dst>(v);
    }
    pos_ += n * sizeof(Src);
    Numbers numbers;
    numbers.data = std::move(out);
    return Value(std::move(numbers));
  }

  Value parse_uniform() {
    const std::uint8_t type = read<std::uint8_t>();
    const std::uint64_t n = read_length();
    // Bools take a bit each; everything else at least a byte.
    if ((type == kBool ? n / 8 : n) > bytes_.size()) fail("uniform array longer than the file");
    switch (type) {
      case kInt8:
        return packed<std::int8_t, std::int32_t>(n);
      case kInt16:
        return packed<std::int16_t, std::int32_t>(n);
      case kInt32:
        return packed<std::int32_t, std::int32_t>(n);
      case kInt64:
        return packed<std::int64_t, std::int64_t>(n);
      case kUint8:
        return packed<std::uint8_t, std::int32_t>(n);
      case kUint16:
        return packed<std::uint16_t, std::int32_t>(n);
      case kReal32:
        return packed<float, float>(n);
      case kReal64:
        return packed<double, double>(n);
      case kReal16: {
        need(n * 2);
        std::vector<float> out(n);
        for (std::uint64_t i = 0; i < n; ++i) {
          std::uint16_t h;
          std::memcpy(&h, bytes_.data() + pos_ + i * 2, 2);
          out[i] = half_to_float(h);
        }
        pos_ += n * 2;
        Numbers numbers;
        numbers.data = std::move(out);
        return Value(std::move(numbers));
      }
      case kBool: {
        const std::uint64_t words = (n + 31) / 32;
        need(words * 4);
        std::vector<std::uint8_t> out(n);
        for (std::uint64_t i = 0; i < n; ++i) {
          std::uint32_t w;
          std::memcpy(&w, bytes_.data() + pos_ + (i / 32) * 4, 4);
          out[i] = static_cast<std::uint8_t>((w >> (i % 32)) & 1u);
        }
        pos_ += words * 4;
        Numbers numbers;
        numbers.data = std::move(out);
        return Value(std::move(numbers));
      }
      case kString: {
        Array items;
        items.reserve(n);
        for (std::uint64_t i = 0; i < n; ++i) items.emplace_back(read_string_body());
        return Value(std::move(items));
      }
      case kTokenRef: {
        Array items;
        items.reserve(n);
        for (std::uint64_t i = 0; i < n; ++i) items.emplace_back(std::string(token(read_length())));
        return Value(std::move(items));
      }
      default:
        fail("unsupported uniform array element type 0x" + hex(type));
    }
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  std::unordered_map<std::uint64_t, std::string> tokens_;
};

}  // namespace

bool is_binary(std::span<const std::uint8_t> bytes) { return !bytes.empty() && bytes[0] == kMagic; }

Value parse_binary(std::span<const std::uint8_t> bytes) {
  return BinaryParser(bytes).parse_document();
}

// ---------------------------------------------------------------------------------------------
// Emitters

namespace {

/// Whether `s` is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF).
bool is_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    int extra = 0;
    std::uint32_t code = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      extra = 1;
      code = c & 0x1Fu;
    } else if (c >= 0xE0 && c <= 0xEF) {
      extra = 2;
      code = c & 0x0Fu;
    } else if (c >= 0xF0 && c <= 0xF4) {
      extra = 3;
      code = c & 0x07u;
    } else {
      return false;
    }
    if (i + std::size_t(extra) >= s.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0u) != 0x80u) return false;
      code = (code << 6) | (cc & 0x3Fu);
    }
    if ((extra == 2 && (code < 0x800 || (code >= 0xD800 && code <= 0xDFFF))) ||
        (extra == 3 && (code < 0x10000 || code > 0x10FFFF)))
      return false;
    i += std::size_t(extra) + 1;
  }
  return true;
}

void append_escaped(std::string& out, std::string_view s) {
  if (!is_utf8(s)) throw NotUtf8{std::string(s)};
  out.push_back('"');
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out.push_back(c);
        }
    }
  }
  out.push_back('"');
}

template <class T>
void append_number(std::string& out, T v) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) throw std::domain_error("non-finite value");
  }
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, result.ptr);
  if constexpr (std::is_floating_point_v<T>) {
    // Keep reals recognisable as reals when read back.
    const std::string_view written(buf, static_cast<std::size_t>(result.ptr - buf));
    if (written.find_first_of(".eE") == std::string_view::npos) out += ".0";
  }
}

}  // namespace

void AsciiEmitter::separator() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (first_.empty()) return;
  if (first_.back()) {
    first_.back() = false;
  } else {
    out_.push_back(',');
  }
}

void AsciiEmitter::begin_array() {
  separator();
  out_.push_back('[');
  first_.push_back(true);
}
void AsciiEmitter::end_array() {
  first_.pop_back();
  out_.push_back(']');
}
void AsciiEmitter::begin_map() {
  separator();
  out_.push_back('{');
  first_.push_back(true);
}
void AsciiEmitter::end_map() {
  first_.pop_back();
  out_.push_back('}');
}
void AsciiEmitter::key(std::string_view k) {
  separator();
  append_escaped(out_, k);
  out_.push_back(':');
  after_key_ = true;
}
void AsciiEmitter::string(std::string_view s) {
  separator();
  append_escaped(out_, s);
}
void AsciiEmitter::boolean(bool b) {
  separator();
  out_ += b ? "true" : "false";
}
void AsciiEmitter::integer(std::int64_t i) {
  separator();
  append_number(out_, i);
}
void AsciiEmitter::real32(float f) {
  separator();
  append_number(out_, f);
}
void AsciiEmitter::real64(double d) {
  separator();
  append_number(out_, d);
}
void AsciiEmitter::uniform(std::span<const std::int32_t> v) {
  begin_array();
  for (const auto x : v) integer(x);
  end_array();
}
void AsciiEmitter::uniform(std::span<const std::int64_t> v) {
  begin_array();
  for (const auto x : v) integer(x);
  end_array();
}
void AsciiEmitter::uniform(std::span<const float> v) {
  begin_array();
  for (const auto x : v) real32(x);
  end_array();
}
void AsciiEmitter::uniform(std::span<const double> v) {
  begin_array();
  for (const auto x : v) real64(x);
  end_array();
}
void AsciiEmitter::uniform_bools(std::span<const std::uint8_t> v) {
  begin_array();
  for (const auto x : v) boolean(x != 0);
  end_array();
}
void AsciiEmitter::newline() { out_.push_back('\n'); }

BinaryEmitter::BinaryEmitter(std::vector<std::uint8_t>& out) : out_(out) {
  byte(kMagic);
  raw(kBinaryMagic);
}

template <class T>
void BinaryEmitter::raw(const T& v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out_.insert(out_.end(), p, p + sizeof(T));
}

void BinaryEmitter::length(std::uint64_t n) {
  if (n < 0xf1) {
    byte(static_cast<std::uint8_t>(n));
  } else if (n <= 0xffff) {
    byte(0xf2);
    raw(static_cast<std::uint16_t>(n));
  } else if (n <= 0xffffffffULL) {
    byte(0xf4);
    raw(static_cast<std::uint32_t>(n));
  } else {
    byte(0xf8);
    raw(static_cast<std::int64_t>(n));
  }
}

void BinaryEmitter::begin_array() { byte(kArrayBegin); }
void BinaryEmitter::end_array() { byte(kArrayEnd); }
void BinaryEmitter::begin_map() { byte(kMapBegin); }
void BinaryEmitter::end_map() { byte(kMapEnd); }

void BinaryEmitter::string(std::string_view s) {
  auto it = tokens_.find(std::string(s));
  if (it == tokens_.end()) {
    const auto id = static_cast<std::int64_t>(tokens_.size());
    it = tokens_.emplace(std::string(s), id).first;
    byte(kTokenDef);
    length(static_cast<std::uint64_t>(id));
    length(s.size());
    out_.insert(out_.end(), s.begin(), s.end());
  }
  byte(kTokenRef);
  length(static_cast<std::uint64_t>(it->second));
}

void BinaryEmitter::boolean(bool b) { byte(b ? kTrue : kFalse); }

void BinaryEmitter::integer(std::int64_t i) {
  if (i >= INT8_MIN && i <= INT8_MAX) {
    byte(kInt8);
    raw(static_cast<std::int8_t>(i));
  } else if (i >= INT16_MIN && i <= INT16_MAX) {
    byte(kInt16);
    raw(static_cast<std::int16_t>(i));
  } else if (i >= INT32_MIN && i <= INT32_MAX) {
    byte(kInt32);
    raw(static_cast<std::int32_t>(i));
  } else {
    byte(kInt64);
    raw(i);
  }
}

void BinaryEmitter::real32(float f) {
  byte(kReal32);
  raw(f);
}
void BinaryEmitter::real64(double d) {
  byte(kReal64);
  raw(d);
}

namespace {
template <class T>
void append_raw(std::vector<std::uint8_t>& out, std::span<const T> v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size_bytes());
}
}  // namespace

void BinaryEmitter::uniform(std::span<const std::int32_t> v) {
  byte(kUniformArray);
  byte(kInt32);
  length(v.size());
  append_raw(out_, v);
}
void BinaryEmitter::uniform(std::span<const std::int64_t> v) {
  byte(kUniformArray);
  byte(kInt64);
  length(v.size());
  append_raw(out_, v);
}
void BinaryEmitter::uniform(std::span<const float> v) {
  byte(kUniformArray);
  byte(kReal32);
  length(v.size());
  append_raw(out_, v);
}
void BinaryEmitter::uniform(std::span<const double> v) {
  byte(kUniformArray);
  byte(kReal64);
  length(v.size());
  append_raw(out_, v);
}
void BinaryEmitter::uniform_bools(std::span<const std::uint8_t> v) {
  byte(kUniformArray);
  byte(kBool);
  length(v.size());
  std::vector<std::uint32_t> words((v.size() + 31) / 32, 0u);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i]) words[i / 32] |= 1u << (i % 32);
  }
  append_raw(out_, std::span<const std::uint32_t>(words));
}

}  // namespace hair::io::hjson
