/// \file
/// Named, typed attribute arrays bound to one domain (point, vertex, primitive or detail).
/// This is the attribute model of every geometry in hairdeform: the groom, the guides, skin
/// meshes and everything the file formats carry through. Values are stored flat: an element is
/// a tuple of `tuple_size()` values; an *array* attribute (Houdini "arraydata") holds a
/// variable number of tuples per element, addressed through `array_offsets()`.
/// Not thread-safe for writing; concurrent reads are fine.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "hair/check.h"

namespace hair {

/// Which elements an attribute has one value (tuple) per.
enum class AttrDomain : std::uint8_t { Point, Vertex, Primitive, Detail };

/// Storage type of an attribute's values.
enum class AttrType : std::uint8_t { Float32, Float64, Int32, Int64, String };

/// Returns "point", "vertex", "primitive" or "detail".
std::string_view domain_name(AttrDomain domain);
/// Returns "float32", "float64", "int32", "int64" or "string".
std::string_view type_name(AttrType type);

template <class T>
constexpr AttrType attr_type_of() {
  if constexpr (std::is_same_v<T, float>)
    return AttrType::Float32;
  else if constexpr (std::is_same_v<T, double>)
    return AttrType::Float64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return AttrType::Int32;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return AttrType::Int64;
  else {
    static_assert(std::is_same_v<T, std::string>, "unsupported attribute value type");
    return AttrType::String;
  }
}

/// One named attribute. For a plain attribute `values()` holds `size() * tuple_size()` values;
/// for an array attribute element e holds `values()[array_offsets()[e] .. array_offsets()[e+1])`,
/// a multiple of `tuple_size()` values.
class Attribute {
 public:
  Attribute(std::string name, AttrType type, int tuple_size, bool is_array, std::int64_t size);
  /// (Written out so that a copy that runs out of memory throws std::bad_alloc cleanly; see
  /// copy_storage in attributes.cc.)
  Attribute(const Attribute& other);
  Attribute& operator=(const Attribute& other);
  Attribute(Attribute&&) noexcept = default;
  Attribute& operator=(Attribute&&) noexcept = default;

  const std::string& name() const { return name_; }
  AttrType type() const { return type_; }
  int tuple_size() const { return tuple_size_; }
  bool is_array() const { return is_array_; }
  bool is_numeric() const { return type_ != AttrType::String; }
  /// Number of elements (points, vertices, primitives, or 1 for detail).
  std::int64_t size() const { return size_; }

  /// Houdini type-info qualifier ("point", "vector", "normal", "color", "quaternion", ...),
  /// empty when the attribute has none. Kept verbatim so it survives a round trip.
  const std::string& qualifier() const { return qualifier_; }
  void set_qualifier(std::string qualifier) { qualifier_ = std::move(qualifier); }

  /// Per-component default values for numeric attributes (may be shorter than tuple_size; the
  /// last one repeats). Used when the attribute grows.
  const std::vector<double>& defaults() const { return defaults_; }
  void set_defaults(std::vector<double> defaults) { defaults_ = std::move(defaults); }

  template <class T>
  std::span<const T> values() const {
    HAIR_CHECK_MSG(type_ == attr_type_of<T>(),
                   "attribute '" << name_ << "' holds " << type_name(type_));
    return std::get<std::vector<T>>(values_);
  }
  template <class T>
  std::span<T> values_for_write() {
    HAIR_CHECK_MSG(type_ == attr_type_of<T>(),
                   "attribute '" << name_ << "' holds " << type_name(type_));
    return std::get<std::vector<T>>(values_);
  }
  /// Number of stored values (all elements, all components).
  std::int64_t values_num() const;

  /// Array attributes only: `size() + 1` offsets into `values()`.
  std::span<const std::int64_t> array_offsets() const;
  /// Array attributes only: replaces all values. `offsets` has `size() + 1` entries starting at 0,
  /// non-decreasing, each span a multiple of tuple_size, ending at `values.size()`.
  template <class T>
  void set_arrays(std::vector<std::int64_t> offsets, std::vector<T> values);

  /// Plain attributes only: replaces all values (`size() * tuple_size()` of them).
  template <class T>
  void set_values(std::vector<T> values) {
    HAIR_CHECK(!is_array_);
    HAIR_CHECK(type_ == attr_type_of<T>());
    HAIR_CHECK_EQ(static_cast<std::int64_t>(values.size()), size_ * tuple_size_);
    values_ = std::move(values);
  }

  /// Changes the element count; new elements get the defaults (numeric), "" (string) or an
  /// empty array.
  void resize(std::int64_t size);

  /// Returns a copy holding only the elements in `indices` (in that order).
  Attribute gather(std::span<const std::int64_t> indices) const;

  /// Exact comparison of name, type, tuple size, qualifier and every value (bit-wise for
  /// floats, so NaNs compare equal to themselves).
  bool same_values(const Attribute& other) const;

 private:
  using Storage = std::variant<std::vector<float>, std::vector<double>, std::vector<std::int32_t>,
                               std::vector<std::int64_t>, std::vector<std::string>>;

  std::string name_;
  AttrType type_;
  int tuple_size_;
  bool is_array_;
  std::int64_t size_ = 0;
  std::string qualifier_;
  std::vector<double> defaults_;
  Storage values_;
  std::vector<std::int64_t> array_offsets_;
};

/// Calls fn with the values of a numeric attribute as a span of their stored type (float,
/// double, int32 or int64), so that a loop over them is compiled per type instead of testing
/// the type at every value. A string attribute is a ContractError.
template <class Fn>
void visit_numeric(const Attribute& a, Fn&& fn) {
  switch (a.type()) {
    case AttrType::Float32:
      fn(a.values<float>());
      return;
    case AttrType::Float64:
      fn(a.values<double>());
      return;
    case AttrType::Int32:
      fn(a.values<std::int32_t>());
      return;
    case AttrType::Int64:
      fn(a.values<std::int64_t>());
      return;
    case AttrType::String:
      break;
  }
  HAIR_CHECK_MSG(false, "attribute '" << a.name() << "' is not numeric");
}

/// The first r_out.size() values of a numeric attribute, converted to float.
inline void copy_as_floats(const Attribute& a, std::span<float> r_out) {
  visit_numeric(a, [&](auto values) {
    HAIR_CHECK(values.size() >= r_out.size());
    for (std::size_t i = 0; i < r_out.size(); ++i) r_out[i] = static_cast<float>(values[i]);
  });
}

/// The attributes of one domain of one geometry, in insertion order; names are unique.
class AttributeSet {
 public:
  explicit AttributeSet(std::int64_t size = 0) : size_(size) {}

  /// Number of elements every attribute in the set has.
  std::int64_t size() const { return size_; }
  /// Resizes every attribute (see Attribute::resize).
  void resize(std::int64_t size);

  /// Adds an attribute; the name must not exist yet. The reference stays valid until the next
  /// add or remove.
  Attribute& add(std::string name, AttrType type, int tuple_size, bool is_array = false);
  /// Adds a copy of `attribute`, whose size must match; replaces one of the same name.
  Attribute& add(Attribute attribute);
  bool contains(std::string_view name) const { return find(name) != nullptr; }
  const Attribute* find(std::string_view name) const;
  Attribute* find_for_write(std::string_view name);
  /// Removes the attribute if present; returns whether it was.
  bool remove(std::string_view name);

  std::span<const Attribute> all() const { return attributes_; }
  std::span<Attribute> all_for_write() { return attributes_; }
  bool empty() const { return attributes_.empty(); }

  /// Returns a set holding only the elements in `indices` of every attribute.
  AttributeSet gather(std::span<const std::int64_t> indices) const;

 private:
  std::int64_t size_;
  std::vector<Attribute> attributes_;
};

}  // namespace hair
