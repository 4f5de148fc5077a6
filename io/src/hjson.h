// Private to hair::io: the JSON document model behind Houdini .geo (ASCII JSON) and .bgeo
// (SideFX binary JSON). Large numeric arrays stay packed (`Numbers`) instead of one Value per
// number, so a million-point file costs about what its data costs.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

namespace hair::io::hjson {

/// A packed array of numbers: a binary uniform array, or an ASCII array whose items are all
/// numbers (int64 when all are integers, else double). Bools are stored as 0/1 bytes.
struct Numbers {
  enum class Kind { Int32, Int64, Float32, Float64, Bool };
  std::variant<std::vector<std::int32_t>, std::vector<std::int64_t>, std::vector<float>,
               std::vector<double>, std::vector<std::uint8_t>>
      data;

  Kind kind() const { return static_cast<Kind>(data.index()); }
  bool is_integer() const { return kind() == Kind::Int32 || kind() == Kind::Int64; }
  std::size_t size() const;
  double real(std::size_t i) const;
  std::int64_t integer(std::size_t i) const;
};

class Value;
using Array = std::vector<Value>;
using Map = std::vector<std::pair<std::string, Value>>;

class Value {
 public:
  using Storage =
      std::variant<std::monostate, bool, std::int64_t, double, std::string, Array, Map, Numbers>;

  Value() = default;
  template <class T>
  Value(T&& v) : storage_(std::forward<T>(v)) {}  // NOLINT: implicit by design

  bool is_null() const { return storage_.index() == 0; }
  bool is_bool() const { return std::holds_alternative<bool>(storage_); }
  bool is_int() const { return std::holds_alternative<std::int64_t>(storage_); }
  bool is_real() const { return std::holds_alternative<double>(storage_); }
  bool is_number() const { return is_int() || is_real(); }
  bool is_string() const { return std::holds_alternative<std::string>(storage_); }
  bool is_array() const { return std::holds_alternative<Array>(storage_); }
  bool is_map() const { return std::holds_alternative<Map>(storage_); }
  bool is_numbers() const { return std::holds_alternative<Numbers>(storage_); }
  /// An array of any kind (items or packed numbers).
  bool is_sequence() const { return is_array() || is_numbers(); }

  bool as_bool() const { return std::get<bool>(storage_); }
  std::int64_t as_int() const { return std::get<std::int64_t>(storage_); }
  double as_number() const { return is_int() ? double(as_int()) : std::get<double>(storage_); }
  const std::string& as_string() const { return std::get<std::string>(storage_); }
  const Array& as_array() const { return std::get<Array>(storage_); }
  Array& as_array() { return std::get<Array>(storage_); }
  const Map& as_map() const { return std::get<Map>(storage_); }
  const Numbers& as_numbers() const { return std::get<Numbers>(storage_); }
  Numbers& as_numbers() { return std::get<Numbers>(storage_); }

  /// Items of an array or packed numbers.
  std::size_t sequence_size() const;

  /// Looks `key` up in a map, or in an array of alternating keys and values (Houdini's
  /// ordered-map convention). Returns nullptr when absent or when this is neither.
  const Value* find(std::string_view key) const;

  /// A short description of the kind for error messages ("an array", "a string", ...).
  std::string_view kind_name() const;

  const Storage& storage() const { return storage_; }

 private:
  Storage storage_;
};

/// A syntax error at a byte offset.
struct ParseError {
  std::size_t offset;
  std::string message;
};

/// Thrown by AsciiEmitter for a key or string that is not UTF-8 text: JSON strings hold only
/// UTF-8, and no escape brings arbitrary bytes back as themselves.
struct NotUtf8 {
  std::string text;
};

/// Whether `bytes` start with the binary JSON magic.
bool is_binary(std::span<const std::uint8_t> bytes);

/// Parses ASCII JSON (nlohmann's SAX parser). Throws ParseError.
Value parse_ascii(std::span<const std::uint8_t> bytes);
/// Parses SideFX binary JSON. Throws ParseError.
Value parse_binary(std::span<const std::uint8_t> bytes);

/// Streaming writer; both encodings share it so the geometry writer is written once.
class Emitter {
 public:
  virtual ~Emitter() = default;
  virtual void begin_array() = 0;
  virtual void end_array() = 0;
  virtual void begin_map() = 0;
  virtual void end_map() = 0;
  /// A map key; the next call writes its value.
  virtual void key(std::string_view k) = 0;
  virtual void string(std::string_view s) = 0;
  virtual void boolean(bool b) = 0;
  virtual void integer(std::int64_t i) = 0;
  virtual void real32(float f) = 0;
  virtual void real64(double d) = 0;
  virtual void uniform(std::span<const std::int32_t> v) = 0;
  virtual void uniform(std::span<const std::int64_t> v) = 0;
  virtual void uniform(std::span<const float> v) = 0;
  virtual void uniform(std::span<const double> v) = 0;
  virtual void uniform_bools(std::span<const std::uint8_t> v) = 0;
  /// Line break hint for readable ASCII output; ignored in binary.
  virtual void newline() {}
};

/// Writes compact ASCII JSON into `out`. Non-finite reals throw std::domain_error.
class AsciiEmitter final : public Emitter {
 public:
  explicit AsciiEmitter(std::string& out) : out_(out) {}
  void begin_array() override;
  void end_array() override;
  void begin_map() override;
  void end_map() override;
  void key(std::string_view k) override;
  void string(std::string_view s) override;
  void boolean(bool b) override;
  void integer(std::int64_t i) override;
  void real32(float f) override;
  void real64(double d) override;
  void uniform(std::span<const std::int32_t> v) override;
  void uniform(std::span<const std::int64_t> v) override;
  void uniform(std::span<const float> v) override;
  void uniform(std::span<const double> v) override;
  void uniform_bools(std::span<const std::uint8_t> v) override;
  void newline() override;

 private:
  void separator();
  std::string& out_;
  std::vector<bool> first_;  // per open container: no item written yet
  bool after_key_ = false;
};

/// Writes SideFX binary JSON (little-endian) into `out`, strings as token definitions and
/// references the way Houdini does.
class BinaryEmitter final : public Emitter {
 public:
  explicit BinaryEmitter(std::vector<std::uint8_t>& out);
  void begin_array() override;
  void end_array() override;
  void begin_map() override;
  void end_map() override;
  void key(std::string_view k) override { string(k); }
  void string(std::string_view s) override;
  void boolean(bool b) override;
  void integer(std::int64_t i) override;
  void real32(float f) override;
  void real64(double d) override;
  void uniform(std::span<const std::int32_t> v) override;
  void uniform(std::span<const std::int64_t> v) override;
  void uniform(std::span<const float> v) override;
  void uniform(std::span<const double> v) override;
  void uniform_bools(std::span<const std::uint8_t> v) override;

 private:
  void byte(std::uint8_t b) { out_.push_back(b); }
  void length(std::uint64_t n);
  template <class T>
  void raw(const T& v);
  std::vector<std::uint8_t>& out_;
  std::unordered_map<std::string, std::int64_t> tokens_;
};

/// The byte offset of the '[' or '{' (outside strings) that opens nesting level `depth + 1`,
/// or 0 if nothing is nested that deep (`depth` >= 1). For messages about too-deep JSON, and to
/// refuse it before parsing.
std::size_t deepest_open_offset(std::span<const std::uint8_t> bytes, std::size_t depth);

}  // namespace hair::io::hjson
