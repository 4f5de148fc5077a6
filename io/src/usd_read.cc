// USD ASCII reader: a parser for the `.usda` grammar (layers, prims, properties, metadata,
// time samples) that keeps what geometry needs, and the BasisCurves -> Geometry mapping.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <stdexcept>
#include <string_view>

#include "hair/io/file_util.h"
#include "hair/io/usd.h"
#include "number_cast.h"
#include "usd_common.h"

namespace hair::io {
namespace fs = std::filesystem;
namespace {

/// A parsed value: numbers (flattened tuples) or strings, with the tuple width of its elements.
struct Value {
  enum class Kind : std::uint8_t { Empty, None, Numbers, Strings };
  Kind kind = Kind::Empty;
  bool is_array = false;
  /// Components per element (1 for scalars).
  int tuple = 1;
  std::vector<double> numbers;
  std::vector<std::string> strings;

  std::int64_t elements() const {
    const std::int64_t n =
        kind == Kind::Numbers ? std::int64_t(numbers.size()) : std::int64_t(strings.size());
    return tuple > 0 ? n / tuple : 0;
  }
};

struct PropertySpec {
  std::string name;
  std::string type;  // without "[]"
  bool is_array = false;
  bool is_relationship = false;
  std::optional<Value> default_value;
  std::map<double, Value> samples;
  std::string interpolation;
  int element_size = 1;
  int line = 0;
};

struct PrimSpec {
  std::string path;
  std::string type;
  std::vector<PropertySpec> properties;
  std::vector<int> children;
  int parent = -1;
  int line = 0;

  const PropertySpec* find(std::string_view name) const {
    for (const PropertySpec& p : properties) {
      if (p.name == name) return &p;
    }
    return nullptr;
  }
};

class Parser {
 public:
  Parser(std::string_view text, const fs::path& path) : s_(text), path_(path) {}

  void parse(std::vector<PrimSpec>& r_prims, std::map<std::string, Value>& r_metadata) {
    if (s_.substr(0, 5) != "#usda") fail("not a USD ASCII layer (it does not start with '#usda')");
    pos_ = s_.find('\n');
    if (pos_ == std::string_view::npos) pos_ = s_.size();
    skip_space();
    if (peek() == '(') parse_metadata(&r_metadata, nullptr, nullptr);
    while (true) {
      skip_space();
      if (at_end()) break;
      parse_prim(r_prims, -1);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(path_, "line " + std::to_string(line_at(pos_)) + ": " + what);
  }
  /// The 1-based line of `pos`. Counted on from the last position asked for (the parser asks in
  /// increasing order), so numbering every prim and property stays linear in the layer's size.
  int line_at(std::size_t pos) const {
    pos = std::min(pos, s_.size());
    if (pos < line_pos_) {
      line_pos_ = 0;
      line_ = 1;
    }
    line_ += static_cast<int>(std::count(s_.begin() + line_pos_, s_.begin() + pos, '\n'));
    line_pos_ = pos;
    return line_;
  }
  /// Nesting deeper than this is refused (each level is a stack frame): tuples hold at most a
  /// matrix's two levels in practice, prim hierarchies a few dozen.
  static constexpr int kMaxTupleNesting = 32;
  static constexpr int kMaxPrimNesting = 512;
  bool at_end() const { return pos_ >= s_.size(); }
  char peek() const { return at_end() ? '\0' : s_[pos_]; }

  /// Skips white space and comments; with `stop_at_newline`, stops before a newline.
  void skip_space(bool stop_at_newline = false) {
    while (!at_end()) {
      const char c = s_[pos_];
      if (c == '\n' && stop_at_newline) return;
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        ++pos_;
      } else if (c == '#') {
        while (!at_end() && s_[pos_] != '\n') ++pos_;
      } else if (c == '/' && pos_ + 1 < s_.size() && s_[pos_ + 1] == '*') {
        const std::size_t end = s_.find("*/", pos_ + 2);
        if (end == std::string_view::npos) fail("unterminated comment");
        pos_ = end + 2;
      } else {
        return;
      }
    }
  }

  void expect(char c) {
    skip_space();
    if (peek() != c) fail(std::string("expected '") + c + "'" + found());
    ++pos_;
  }
  bool accept(char c) {
    skip_space();
    if (peek() != c) return false;
    ++pos_;
    return true;
  }
  std::string found() const {
    if (at_end()) return " at the end of the file";
    std::size_t e = pos_;
    while (e < s_.size() && e - pos_ < 20 && s_[e] != '\n') ++e;
    return ", found " + quote(s_.substr(pos_, e - pos_));
  }

  static bool word_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '.' ||
           c == '-' || c == '+';
  }
  /// An identifier, keyword or namespaced name (may contain ':' and '.').
  std::string_view word() {
    skip_space();
    const std::size_t b = pos_;
    while (!at_end() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' ||
                         s_[pos_] == ':' || s_[pos_] == '.')) {
      ++pos_;
    }
    if (b == pos_) fail("expected a name" + found());
    return s_.substr(b, pos_ - b);
  }

  std::string string_literal() {
    skip_space();
    const char q = peek();
    if (q != '"' && q != '\'') fail("expected a string" + found());
    const bool triple = s_.substr(pos_, 3) == std::string(3, q);
    pos_ += triple ? 3 : 1;
    std::string out;
    while (true) {
      if (at_end()) fail("unterminated string");
      const char c = s_[pos_];
      if (triple ? s_.substr(pos_, 3) == std::string(3, q) : c == q) {
        pos_ += triple ? 3 : 1;
        return out;
      }
      if (c == '\n' && !triple) fail("unterminated string");
      if (c == '\\' && pos_ + 1 < s_.size()) {
        const char e = s_[pos_ + 1];
        out += e == 'n' ? '\n' : e == 't' ? '\t' : e;
        pos_ += 2;
        continue;
      }
      out += c;
      ++pos_;
    }
  }

  double number() {
    skip_space();
    std::size_t e = pos_;
    while (e < s_.size() && word_char(s_[e]) && s_[e] != ':') ++e;
    std::string_view text = s_.substr(pos_, e - pos_);
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double v = 0.0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
      fail("expected a number" + found());
    }
    pos_ = e;
    return v;
  }

  bool number_ahead() {
    skip_space();
    const char c = peek();
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.')
      return true;
    return s_.substr(pos_, 3) == "inf" || s_.substr(pos_, 3) == "nan";
  }

  /// One scalar or tuple element into `r`; returns its component count.
  int element(Value& r, int depth = 0) {
    skip_space();
    const char c = peek();
    if (c == '(') {
      if (depth >= kMaxTupleNesting)
        fail("tuples nested deeper than " + std::to_string(kMaxTupleNesting) + " levels");
      ++pos_;
      int n = 0;
      while (!accept(')')) {
        if (n > 0) expect(',');
        if (accept(')')) break;  // trailing comma
        n += element(r, depth + 1);
      }
      return n;
    }
    if (c == '"' || c == '\'') {
      r.kind = Value::Kind::Strings;
      r.strings.push_back(string_literal());
      return 1;
    }
    if (c == '<' || c == '@') {
      const char close = c == '<' ? '>' : '@';
      const std::size_t end = s_.find(close, pos_ + 1);
      if (end == std::string_view::npos) fail("unterminated path or asset");
      r.kind = Value::Kind::Strings;
      r.strings.emplace_back(s_.substr(pos_ + 1, end - pos_ - 1));
      pos_ = end + 1;
      return 1;
    }
    if (number_ahead()) {
      r.kind = Value::Kind::Numbers;
      r.numbers.push_back(number());
      return 1;
    }
    const std::string_view w = word();
    if (w == "true" || w == "false") {
      r.kind = Value::Kind::Numbers;
      r.numbers.push_back(w == "true" ? 1.0 : 0.0);
      return 1;
    }
    if (w == "None") {
      r.kind = Value::Kind::None;
      return 0;
    }
    r.kind = Value::Kind::Strings;  // a bare token
    r.strings.emplace_back(w);
    return 1;
  }

  Value value() {
    Value r;
    skip_space();
    if (peek() == '{') {  // a dictionary: kept only as "something"
      skip_balanced('{', '}');
      r.kind = Value::Kind::Strings;
      return r;
    }
    if (peek() == '[') {
      ++pos_;
      r.is_array = true;
      std::int64_t count = 0;
      int tuple = -1;
      while (!accept(']')) {
        if (count > 0) expect(',');
        if (accept(']')) break;
        const int n = element(r);
        if (tuple >= 0 && n != tuple) fail("array elements of different sizes");
        tuple = n;
        ++count;
      }
      r.tuple = std::max(tuple, 1);
      if (count == 0) r.kind = Value::Kind::Numbers;
      return r;
    }
    r.tuple = std::max(element(r), 1);
    return r;
  }

  void skip_balanced(char open, char close) {
    expect(open);
    int depth = 1;
    while (depth > 0) {
      if (at_end()) fail(std::string("unbalanced '") + open + "'");
      const char c = s_[pos_];
      if (c == '"' || c == '\'') {
        string_literal();
        continue;
      }
      if (c == '#') {
        skip_space();
        continue;
      }
      if (c == open) ++depth;
      if (c == close) --depth;
      ++pos_;
    }
  }

  /// `( key = value ... )`. Layer metadata go to `r_layer`; property metadata set
  /// interpolation / elementSize.
  void parse_metadata(std::map<std::string, Value>* r_layer, std::string* r_interpolation,
                      int* r_element_size) {
    expect('(');
    while (!accept(')')) {
      skip_space();
      if (peek() == '"' || peek() == '\'') {  // a doc string
        string_literal();
        continue;
      }
      std::string_view key = word();
      if (key == "prepend" || key == "append" || key == "add" || key == "delete" ||
          key == "reorder")
        key = word();
      if (accept(';')) continue;
      expect('=');
      skip_space();
      if (peek() == '{') {
        skip_balanced('{', '}');
        accept(';');
        continue;
      }
      Value v = value();
      if (r_layer != nullptr) (*r_layer)[std::string(key)] = v;
      if (key == "interpolation" && r_interpolation != nullptr && v.kind == Value::Kind::Strings &&
          !v.strings.empty()) {
        *r_interpolation = v.strings.front();
      }
      if (key == "elementSize" && r_element_size != nullptr && v.kind == Value::Kind::Numbers &&
          !v.numbers.empty()) {
        const double size = v.numbers.front();
        if (!(size >= 1) || !fits_integer<int>(size)) fail("elementSize must be at least 1");
        *r_element_size = static_cast<int>(size);
      }
      accept(';');
    }
  }

  void parse_prim(std::vector<PrimSpec>& r_prims, int parent, int depth = 0) {
    if (depth >= kMaxPrimNesting)
      fail("prims nested deeper than " + std::to_string(kMaxPrimNesting) + " levels");
    const std::string_view specifier = word();
    if (specifier != "def" && specifier != "over" && specifier != "class") {
      fail("expected a prim ('def', 'over' or 'class'), found " + quote(specifier));
    }
    PrimSpec prim;
    prim.line = line_at(pos_);
    skip_space();
    if (peek() != '"') prim.type = std::string(word());
    const std::string name = string_literal();
    prim.path = (parent >= 0 ? r_prims[parent].path : std::string()) + "/" + name;
    prim.parent = parent;
    skip_space();
    if (peek() == '(') parse_metadata(nullptr, nullptr, nullptr);
    const int index = static_cast<int>(r_prims.size());
    r_prims.push_back(std::move(prim));
    if (parent >= 0) r_prims[parent].children.push_back(index);
    expect('{');
    while (!accept('}')) {
      skip_space();
      const std::size_t start = pos_;
      const std::string_view w = word();
      if (w == "def" || w == "over" || w == "class") {
        pos_ = start;
        parse_prim(r_prims, index, depth + 1);
      } else if (w == "variantSet" || w == "variantSets") {
        fail("variant sets are not supported; flatten the layer first");
      } else if (w == "reorder") {
        while (!at_end() && s_[pos_] != '\n') ++pos_;
      } else {
        pos_ = start;
        parse_property(r_prims[index]);
      }
    }
  }

  void parse_property(PrimSpec& prim) {
    PropertySpec spec;
    spec.line = line_at(pos_);
    std::string_view w = word();
    if (w == "custom") w = word();
    if (w == "uniform" || w == "varying" || w == "config") w = word();
    if (w == "rel") {
      spec.is_relationship = true;
    } else {
      spec.type = std::string(w);
      if (s_.substr(pos_, 2) == "[]") {
        spec.is_array = true;
        pos_ += 2;
      }
    }
    std::string name(word());
    enum class Part { Default, Samples, Other } part = Part::Default;
    for (const char* suffix : {".timeSamples", ".connect", ".spline"}) {
      const std::size_t n = std::strlen(suffix);
      if (name.size() > n && name.compare(name.size() - n, n, suffix) == 0) {
        part = std::strcmp(suffix, ".timeSamples") == 0 ? Part::Samples : Part::Other;
        name.resize(name.size() - n);
      }
    }
    spec.name = name;
    PropertySpec* target = nullptr;
    for (PropertySpec& p : prim.properties) {
      if (p.name == name) target = &p;
    }
    if (target == nullptr) {
      prim.properties.push_back(spec);
      target = &prim.properties.back();
    }
    skip_space(true);
    if (accept('=')) {
      skip_space();
      if (part == Part::Samples) {
        expect('{');
        while (!accept('}')) {
          const double t = number();
          expect(':');
          target->samples[t] = value();
          accept(',');
        }
      } else if (part == Part::Other || spec.is_relationship) {
        value();
      } else {
        target->default_value = value();
      }
    }
    skip_space(true);
    if (peek() == '(') parse_metadata(nullptr, &target->interpolation, &target->element_size);
  }

  std::string_view s_;
  const fs::path& path_;
  std::size_t pos_ = 0;
  mutable std::size_t line_pos_ = 0;  // line_at's cache: line_ is the line of line_pos_
  mutable int line_ = 1;
};

/// How a USD value type maps onto an attribute.
struct TypeInfo {
  AttrType type = AttrType::Float32;
  int tuple = 1;
  std::string qualifier;
  bool quaternion = false;
  bool ok = false;
};

TypeInfo type_info(const std::string& t) {
  TypeInfo r;
  r.ok = true;
  const auto tail = [&](const char* prefix) {
    return t.rfind(prefix, 0) == 0 ? t.substr(std::strlen(prefix)) : std::string("#");
  };
  const auto precision = [&](const std::string& suffix) {
    r.type = suffix == "d" ? AttrType::Float64 : AttrType::Float32;
    return suffix == "f" || suffix == "d" || suffix == "h";
  };
  if (t == "float" || t == "half") return r;
  if (t == "double") return {AttrType::Float64, 1, "", false, true};
  for (const char* base : {"float", "half", "double"}) {
    for (int n = 2; n <= 4; ++n) {
      if (t == std::string(base) + std::to_string(n)) {
        return {std::strcmp(base, "double") == 0 ? AttrType::Float64 : AttrType::Float32, n, "",
                false, true};
      }
    }
  }
  const std::pair<const char*, const char*> vec3[] = {{"point3", "point"},
                                                      {"vector3", "vector"},
                                                      {"normal3", "normal"},
                                                      {"color3", "color"},
                                                      {"texCoord3", "texturecoord"}};
  for (const auto& [prefix, qualifier] : vec3) {
    if (precision(tail(prefix))) {
      r.tuple = 3;
      r.qualifier = qualifier;
      return r;
    }
  }
  if (precision(tail("texCoord2"))) {
    r.tuple = 2;
    r.qualifier = "texturecoord";
    return r;
  }
  if (precision(tail("color4"))) {
    r.tuple = 4;
    r.qualifier = "color";
    return r;
  }
  if (precision(tail("quat"))) {
    r.tuple = 4;
    r.qualifier = "quaternion";
    r.quaternion = true;
    return r;
  }
  if (t == "int" || t == "bool" || t == "uchar") return {AttrType::Int32, 1, "", false, true};
  for (int n = 2; n <= 4; ++n) {
    if (t == "int" + std::to_string(n)) return {AttrType::Int32, n, "", false, true};
  }
  if (t == "int64" || t == "uint" || t == "uint64") return {AttrType::Int64, 1, "", false, true};
  if (t == "string" || t == "token" || t == "asset") return {AttrType::String, 1, "", false, true};
  return {};
}

/// Value of a property at `time` (USD's rules: samples before defaults when a time is given;
/// linear interpolation of numbers between samples, held outside them and for other types).
std::optional<Value> value_at(const PropertySpec& p, std::optional<double> time, bool interpolate) {
  if (!p.samples.empty() && (time || !p.default_value)) {
    const double t = time.value_or(p.samples.begin()->first);
    auto hi = p.samples.lower_bound(t);
    if (hi == p.samples.end()) return std::prev(hi)->second;
    if (hi->first == t || hi == p.samples.begin()) return hi->second;
    const auto lo = std::prev(hi);
    const Value& a = lo->second;
    const Value& b = hi->second;
    if (!interpolate || a.kind != Value::Kind::Numbers || b.kind != Value::Kind::Numbers ||
        a.numbers.size() != b.numbers.size()) {
      return a;
    }
    Value r = a;
    const double f = (t - lo->first) / (hi->first - lo->first);
    for (std::size_t i = 0; i < r.numbers.size(); ++i)
      r.numbers[i] = a.numbers[i] + f * (b.numbers[i] - a.numbers[i]);
    return r;
  }
  if (p.default_value) return p.default_value;
  return std::nullopt;
}

/// A property converted to an attribute of one domain.
Attribute make_attribute(const std::string& name, const TypeInfo& info, int element_size,
                         const Value& v, std::int64_t elements) {
  const int tuple = info.tuple * element_size;
  Attribute a(name, info.type, tuple, false, elements);
  a.set_qualifier(info.qualifier);
  const std::size_t n = static_cast<std::size_t>(elements) * tuple;
  // (Thrown to the caller, which names the property.)
  const auto out_of_range = [&](std::size_t i) {
    throw std::out_of_range("value " + std::to_string(i) + " (" +
                            usd_detail::number_text(v.numbers[i]) + ") is outside the range of " +
                            std::string(type_name(info.type)));
  };
  switch (info.type) {
    case AttrType::Float32: {
      std::vector<float> out(n);
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(v.numbers[i]);
      if (info.quaternion) {  // USD (real, i, j, k) -> Houdini (i, j, k, real)
        for (std::size_t e = 0; e + 3 < n; e += 4)
          std::rotate(out.begin() + e, out.begin() + e + 1, out.begin() + e + 4);
      }
      a.set_values(std::move(out));
      break;
    }
    case AttrType::Float64: {
      std::vector<double> out(v.numbers.begin(), v.numbers.begin() + n);
      if (info.quaternion) {
        for (std::size_t e = 0; e + 3 < n; e += 4)
          std::rotate(out.begin() + e, out.begin() + e + 1, out.begin() + e + 4);
      }
      a.set_values(std::move(out));
      break;
    }
    case AttrType::Int32: {
      std::vector<std::int32_t> out(n);
      for (std::size_t i = 0; i < n; ++i) {
        if (!fits_integer<std::int32_t>(v.numbers[i])) out_of_range(i);
        out[i] = static_cast<std::int32_t>(v.numbers[i]);
      }
      a.set_values(std::move(out));
      break;
    }
    case AttrType::Int64: {
      std::vector<std::int64_t> out(n);
      for (std::size_t i = 0; i < n; ++i) {
        if (!fits_integer<std::int64_t>(v.numbers[i])) out_of_range(i);
        out[i] = static_cast<std::int64_t>(v.numbers[i]);
      }
      a.set_values(std::move(out));
      break;
    }
    case AttrType::String:
      a.set_values(std::vector<std::string>(v.strings.begin(), v.strings.begin() + n));
      break;
  }
  return a;
}

/// Appends the values of `b` to `a` (same name, type and tuple size).
void append_values(Attribute& a, const Attribute& b) {
  const std::int64_t old = a.size();
  a.resize(old + b.size());
  const auto copy = [&]<class T>(T) {
    const auto src = b.values<T>();
    std::copy(src.begin(), src.end(), a.values_for_write<T>().begin() + old * a.tuple_size());
  };
  usd_detail::dispatch_type(a.type(), copy);
}

}  // namespace

struct UsdLayer::Data {
  fs::path path;
  std::vector<PrimSpec> prims;
  std::map<std::string, Value> metadata;

  Geometry curves_of(const PrimSpec& prim, std::optional<double> time, Warnings* r_warnings) const;
};

UsdLayer::UsdLayer(const fs::path& path) : UsdLayer(read_file_bytes(path), path) {}

UsdLayer::UsdLayer(std::span<const std::uint8_t> bytes, const fs::path& path)
    : data_(std::make_unique<Data>()) {
  data_->path = path;
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.substr(0, 8) == "PXR-USDC") {
    throw IoError(
        path, "a binary USD crate file; only USD ASCII (.usda) is read (convert it with usdcat)");
  }
  Parser(text, path).parse(data_->prims, data_->metadata);
}

UsdLayer::~UsdLayer() = default;
UsdLayer::UsdLayer(UsdLayer&&) noexcept = default;
UsdLayer& UsdLayer::operator=(UsdLayer&&) noexcept = default;

double UsdLayer::metadata_number(const std::string& key) const {
  const auto it = data_->metadata.find(key);
  if (it == data_->metadata.end() || it->second.kind != Value::Kind::Numbers ||
      it->second.numbers.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return it->second.numbers.front();
}

std::vector<double> UsdLayer::time_codes() const {
  std::vector<double> times;
  for (const PrimSpec& prim : data_->prims) {
    if (prim.type != "BasisCurves") continue;
    for (const PropertySpec& p : prim.properties) {
      for (const auto& [t, v] : p.samples) times.push_back(t);
    }
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

Geometry UsdLayer::Data::curves_of(const PrimSpec& prim, std::optional<double> time,
                                   Warnings* r_warnings) const {
  const std::string where = "prim <" + prim.path + ">";
  const auto fail = [&](const PropertySpec* p, const std::string& what) {
    throw IoError(path, where +
                            (p != nullptr ? " property '" + p->name + "' (line " +
                                                std::to_string(p->line) + ")"
                                          : "") +
                            ": " + what);
  };
  const auto warn = [&](const std::string& w) {
    if (r_warnings != nullptr) r_warnings->push_back(path.string() + ": " + where + ": " + w);
  };
  // Transforms would move the curves; they are not applied, so they are refused.
  for (int i = static_cast<int>(&prim - prims.data()); i >= 0; i = prims[i].parent) {
    if (const PropertySpec* order = prims[i].find("xformOpOrder")) {
      const auto v = value_at(*order, time, false);
      if (v && !v->strings.empty()) {
        throw IoError(
            path,
            "prim <" + prims[i].path +
                "> has a transform (xformOpOrder); transforms are not applied, flatten them first");
      }
    }
  }
  const auto token = [&](const char* name, const std::string& fallback) {
    const PropertySpec* p = prim.find(name);
    if (p == nullptr) return fallback;
    const auto v = value_at(*p, time, false);
    return v && !v->strings.empty() ? v->strings.front() : fallback;
  };
  const std::string type = token("type", "cubic");
  const std::string wrap = token("wrap", "nonperiodic");
  if (wrap == "periodic") fail(prim.find("wrap"), "periodic (closed) curves are not supported");
  if (type != "linear")
    warn("curves of type " + quote(type) + ", basis " + quote(token("basis", "bezier")) +
         " are read as their control points");

  const PropertySpec* counts_spec = prim.find("curveVertexCounts");
  const PropertySpec* points_spec = prim.find("points");
  if (counts_spec == nullptr || points_spec == nullptr)
    fail(nullptr, "BasisCurves without curveVertexCounts or points");
  const auto counts = value_at(*counts_spec, time, false);
  auto points = value_at(*points_spec, time, true);
  if (!counts || counts->kind != Value::Kind::Numbers) fail(counts_spec, "has no value");
  // An empty array has no tuples to count: no curves, no points.
  if (points && points->kind == Value::Kind::Numbers && points->numbers.empty()) points->tuple = 3;
  if (!points || points->kind != Value::Kind::Numbers || points->tuple != 3)
    fail(points_spec, "has no 3-component value");

  Geometry g;
  const std::int64_t points_num = points->elements();
  std::int64_t total = 0;
  for (std::size_t c = 0; c < counts->numbers.size(); ++c) {
    const double n = counts->numbers[c];
    if (!(n >= 1) || n != std::floor(n) || !fits_integer<int>(n))
      fail(counts_spec,
           "curve " + std::to_string(c) + " has " + usd_detail::number_text(n) + " vertices");
    total += static_cast<std::int64_t>(n);
    if (total > points_num) break;
    g.prim_offsets.push_back(static_cast<int>(total));
    g.prim_closed.push_back(0);
  }
  if (total != points_num) {
    fail(counts_spec, "the vertex counts add up to " + std::to_string(total) + " but there are " +
                          std::to_string(points_num) + " points");
  }
  const std::int64_t curves_num = g.prims_num();
  g.vertex_points.resize(points_num);
  for (std::int64_t i = 0; i < points_num; ++i) g.vertex_points[i] = static_cast<int>(i);
  g.points.resize(points_num);
  g.vertices.resize(points_num);
  g.prims.resize(curves_num);
  g.points.add(
      make_attribute("P", {AttrType::Float32, 3, "point", false, true}, 1, *points, points_num));

  static const std::map<std::string, std::string> renamed = {
      {"velocities", "v"},  {"accelerations", "accel"},      {"widths", "width"},
      {"normals", "N"},     {"primvars:displayColor", "Cd"}, {"primvars:displayOpacity", "Alpha"},
      {"primvars:st", "uv"}};
  static const char* ignored[] = {"type",        "basis",       "wrap",       "curveVertexCounts",
                                  "points",      "extent",      "visibility", "purpose",
                                  "orientation", "doubleSided", "proxyPrim",  "xformOpOrder"};
  for (const PropertySpec& p : prim.properties) {
    if (p.is_relationship ||
        std::find(std::begin(ignored), std::end(ignored), p.name) != std::end(ignored))
      continue;
    if (p.name.size() > 8 && p.name.compare(p.name.size() - 8, 8, ":indices") == 0) continue;
    std::string name;
    if (const auto it = renamed.find(p.name); it != renamed.end()) {
      name = it->second;
    } else if (p.name.rfind("primvars:", 0) == 0) {
      name = p.name.substr(9);
      std::replace(name.begin(), name.end(), ':', '_');
    } else {
      warn("property '" + p.name + "' is not a primvar or a curve property; not read");
      continue;
    }
    const TypeInfo info = type_info(p.type);
    if (!info.ok) {
      warn("property '" + p.name + "' has type " + p.type +
           ", which has no attribute equivalent; not read");
      continue;
    }
    auto value =
        value_at(p, time, info.type == AttrType::Float32 || info.type == AttrType::Float64);
    if (!value || value->kind == Value::Kind::None || value->kind == Value::Kind::Empty) continue;
    if ((info.type == AttrType::String) != (value->kind == Value::Kind::Strings) &&
        value->elements() > 0) {
      fail(&p, "the value does not match the type " + p.type);
    }
    // (An empty array has no tuples to count.)
    if (value->kind == Value::Kind::Numbers && value->numbers.empty()) value->tuple = info.tuple;
    if (value->tuple != info.tuple) {
      fail(&p, "elements have " + std::to_string(value->tuple) + " components, " + p.type +
                   " has " + std::to_string(info.tuple));
    }
    // Indexed primvars are expanded.
    if (const PropertySpec* idx = prim.find(p.name + ":indices")) {
      const auto indices = value_at(*idx, time, false);
      if (indices && indices->kind == Value::Kind::Numbers) {
        Value expanded = *value;
        expanded.numbers.clear();
        expanded.strings.clear();
        const std::int64_t available = value->elements();
        for (const double d : indices->numbers) {
          if (!(d >= 0 && d < static_cast<double>(available)))
            fail(idx, "index " + usd_detail::number_text(d) + " is outside the " +
                          std::to_string(available) + " values");
          const auto k = static_cast<std::int64_t>(d);
          for (int c = 0; c < value->tuple; ++c) {
            if (value->kind == Value::Kind::Numbers)
              expanded.numbers.push_back(value->numbers[k * value->tuple + c]);
            else
              expanded.strings.push_back(value->strings[k * value->tuple + c]);
          }
        }
        value = std::move(expanded);
      }
    }
    const bool per_vertex_default = p.name == "widths" || p.name == "normals" ||
                                    p.name == "velocities" || p.name == "accelerations";
    const std::string interpolation = !p.interpolation.empty() ? p.interpolation
                                      : per_vertex_default     ? "vertex"
                                                               : "constant";
    AttrDomain domain = AttrDomain::Detail;
    std::int64_t expected = 1;
    if (interpolation == "vertex" || interpolation == "faceVarying" ||
        (interpolation == "varying" && type == "linear")) {
      domain = AttrDomain::Point;
      expected = points_num;
    } else if (interpolation == "uniform") {
      domain = AttrDomain::Primitive;
      expected = curves_num;
    } else if (interpolation != "constant") {
      fail(&p, "interpolation " + quote(interpolation) + " is not supported for curves of type " +
                   quote(type));
    }
    const std::int64_t have = value->elements() / p.element_size;
    if (have != expected || value->elements() % p.element_size != 0) {
      fail(&p, interpolation + " interpolation needs " + std::to_string(expected) + " values of " +
                   std::to_string(p.element_size * info.tuple) + " components, it has " +
                   std::to_string(value->elements()) + " of " + std::to_string(info.tuple));
    }
    TypeInfo mapped = info;
    if (name == "v" || name == "accel") mapped.qualifier = "vector";
    AttributeSet& set = g.attributes(domain);
    if (set.contains(name)) {
      warn("property '" + p.name + "' maps to attribute '" + name +
           "', which another property already filled; not read");
      continue;
    }
    try {
      set.add(make_attribute(name, mapped, p.element_size, *value, expected));
    } catch (const std::out_of_range& e) {
      fail(&p, e.what());
    }
  }
  // <name> with elementSize plus <name>_count: an array attribute padded by our writer.
  for (const AttrDomain d : {AttrDomain::Point, AttrDomain::Primitive, AttrDomain::Detail}) {
    AttributeSet& set = g.attributes(d);
    std::vector<std::string> counted;
    for (const Attribute& a : set.all()) {
      const Attribute* count = set.find(a.name() + "_count");
      if (count != nullptr && count->type() == AttrType::Int32 && count->tuple_size() == 1)
        counted.push_back(a.name());
    }
    for (const std::string& name : counted) {
      const Attribute padded = *set.find(name);
      const auto tuples = set.find(name + "_count")->values<std::int32_t>();
      const PropertySpec* spec =
          prim.find(name == "Cd" ? "primvars:displayColor" : "primvars:" + name);
      const TypeInfo info = spec != nullptr ? type_info(spec->type) : TypeInfo{};
      const int tuple = info.ok ? info.tuple : 1;
      std::vector<std::int64_t> offsets{0};
      for (std::int64_t e = 0; e < padded.size(); ++e) {
        if (tuples[e] < 0 || std::int64_t(tuples[e]) * tuple > padded.tuple_size()) {
          fail(spec, "element " + std::to_string(e) + " has count " + std::to_string(tuples[e]) +
                         " in '" + name + "_count', more than its " +
                         std::to_string(padded.tuple_size() / tuple) + " values");
        }
        offsets.push_back(offsets.back() + std::int64_t(tuples[e]) * tuple);
      }
      Attribute array(name, padded.type(), tuple, true, padded.size());
      array.set_qualifier(padded.qualifier());
      const auto unpad = [&]<class T>(T) {
        const auto values = padded.values<T>();
        std::vector<T> flat;
        flat.reserve(offsets.back());
        for (std::int64_t e = 0; e < padded.size(); ++e) {
          const auto first = values.begin() + e * padded.tuple_size();
          flat.insert(flat.end(), first, first + (offsets[e + 1] - offsets[e]));
        }
        array.set_arrays(offsets, std::move(flat));
      };
      usd_detail::dispatch_type(padded.type(), unpad);
      set.remove(name + "_count");
      set.add(std::move(array));
    }
  }
  return g;
}

Geometry UsdLayer::geometry(std::optional<double> time, Warnings* r_warnings) const {
  std::optional<Geometry> out;
  std::string first_path;
  for (const PrimSpec& prim : data_->prims) {
    if (prim.type != "BasisCurves") continue;
    Geometry g = data_->curves_of(prim, time, r_warnings);
    if (!out) {
      out = std::move(g);
      first_path = prim.path;
      continue;
    }
    // Several curve prims are concatenated; they must carry the same attributes.
    for (const AttrDomain d : {AttrDomain::Point, AttrDomain::Primitive, AttrDomain::Detail}) {
      const auto& have = out->attributes(d).all();
      const auto& add = g.attributes(d).all();
      bool same = have.size() == add.size();
      for (std::size_t i = 0; same && i < have.size(); ++i) {
        same = have[i].name() == add[i].name() && have[i].type() == add[i].type() &&
               have[i].tuple_size() == add[i].tuple_size();
        if (same && d == AttrDomain::Detail) same = have[i].same_values(add[i]);
      }
      if (!same) {
        throw IoError(data_->path, "prims <" + first_path + "> and <" + prim.path +
                                       "> have different " + std::string(domain_name(d)) +
                                       " primvars; they cannot be read as one curve set");
      }
    }
    const int base = static_cast<int>(out->points_num());
    for (std::size_t i = 0; i < out->points.all().size(); ++i)
      append_values(out->points.all_for_write()[i], g.points.all()[i]);
    for (std::size_t i = 0; i < out->prims.all().size(); ++i)
      append_values(out->prims.all_for_write()[i], g.prims.all()[i]);
    out->points.resize(base + g.points_num());
    out->prims.resize(out->prims_num() + g.prims_num());
    for (int c = 0; c < g.prims_num(); ++c) {
      out->prim_offsets.push_back(base + g.prim_offsets[c + 1]);
      out->prim_closed.push_back(0);
    }
    for (int v = 0; v < g.vertices_num(); ++v) out->vertex_points.push_back(base + v);
    out->vertices.resize(out->vertices_num());
  }
  if (!out) throw IoError(data_->path, "no BasisCurves prim in the layer");
  return std::move(*out);
}

Geometry read_usda(const fs::path& path, std::optional<double> time_code, Warnings* r_warnings) {
  return UsdLayer(path).geometry(time_code, r_warnings);
}

}  // namespace hair::io
