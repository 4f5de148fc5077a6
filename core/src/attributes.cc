#include "hair/attributes.h"

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <utility>

namespace hair {

std::string_view domain_name(AttrDomain domain) {
  switch (domain) {
    case AttrDomain::Point:
      return "point";
    case AttrDomain::Vertex:
      return "vertex";
    case AttrDomain::Primitive:
      return "primitive";
    case AttrDomain::Detail:
      return "detail";
  }
  return "?";
}

std::string_view type_name(AttrType type) {
  switch (type) {
    case AttrType::Float32:
      return "float32";
    case AttrType::Float64:
      return "float64";
    case AttrType::Int32:
      return "int32";
    case AttrType::Int64:
      return "int64";
    case AttrType::String:
      return "string";
  }
  return "?";
}

namespace {

using Storage = std::variant<std::vector<float>, std::vector<double>, std::vector<std::int32_t>,
                             std::vector<std::int64_t>, std::vector<std::string>>;

Storage make_storage(AttrType type) {
  switch (type) {
    case AttrType::Float32:
      return std::vector<float>();
    case AttrType::Float64:
      return std::vector<double>();
    case AttrType::Int32:
      return std::vector<std::int32_t>();
    case AttrType::Int64:
      return std::vector<std::int64_t>();
    case AttrType::String:
      return std::vector<std::string>();
  }
  return std::vector<float>();
}

/// A copy of `storage` made in place, without std::variant's copy constructor: when copying the
/// held vector throws (std::bad_alloc), libstdc++ 12's copy constructor destroys the variant it
/// was building with its index still unset, an out-of-range jump that crashes the process.
/// Built in place, a copy that throws leaves no variant behind to destroy.
Storage copy_storage(const Storage& storage) {
  return std::visit(
      [](const auto& values) {
        return Storage(std::in_place_type<std::decay_t<decltype(values)>>, values);
      },
      storage);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return false;
  if constexpr (std::is_floating_point_v<T>) {
    return a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
  } else {
    return a == b;
  }
}

}  // namespace

Attribute::Attribute(std::string name, AttrType type, int tuple_size, bool is_array,
                     std::int64_t size)
    : name_(std::move(name)),
      type_(type),
      tuple_size_(tuple_size),
      is_array_(is_array),
      values_(make_storage(type)) {
  HAIR_CHECK_GE(tuple_size, 1);
  HAIR_CHECK_GE(size, 0);
  if (is_array_) array_offsets_.assign(1, 0);
  resize(size);
}

Attribute::Attribute(const Attribute& other)
    : name_(other.name_),
      type_(other.type_),
      tuple_size_(other.tuple_size_),
      is_array_(other.is_array_),
      size_(other.size_),
      qualifier_(other.qualifier_),
      defaults_(other.defaults_),
      values_(copy_storage(other.values_)),
      array_offsets_(other.array_offsets_) {}

Attribute& Attribute::operator=(const Attribute& other) {
  if (this != &other) *this = Attribute(other);
  return *this;
}

std::int64_t Attribute::values_num() const {
  return std::visit([](const auto& v) { return static_cast<std::int64_t>(v.size()); }, values_);
}

std::span<const std::int64_t> Attribute::array_offsets() const {
  HAIR_CHECK_MSG(is_array_, "attribute '" << name_ << "' is not an array attribute");
  return array_offsets_;
}

template <class T>
void Attribute::set_arrays(std::vector<std::int64_t> offsets, std::vector<T> values) {
  HAIR_CHECK(is_array_);
  HAIR_CHECK(type_ == attr_type_of<T>());
  HAIR_CHECK_EQ(static_cast<std::int64_t>(offsets.size()), size_ + 1);
  HAIR_CHECK_EQ(offsets.front(), 0);
  HAIR_CHECK_EQ(offsets.back(), static_cast<std::int64_t>(values.size()));
  for (std::size_t i = 1; i < offsets.size(); ++i) {
    HAIR_CHECK_LE(offsets[i - 1], offsets[i]);
    HAIR_CHECK_EQ((offsets[i] - offsets[i - 1]) % tuple_size_, 0);
  }
  array_offsets_ = std::move(offsets);
  values_ = std::move(values);
}

template void Attribute::set_arrays(std::vector<std::int64_t>, std::vector<float>);
template void Attribute::set_arrays(std::vector<std::int64_t>, std::vector<double>);
template void Attribute::set_arrays(std::vector<std::int64_t>, std::vector<std::int32_t>);
template void Attribute::set_arrays(std::vector<std::int64_t>, std::vector<std::int64_t>);
template void Attribute::set_arrays(std::vector<std::int64_t>, std::vector<std::string>);

void Attribute::resize(std::int64_t size) {
  HAIR_CHECK_GE(size, 0);
  if (is_array_) {
    const std::int64_t end = array_offsets_[std::min(size, size_)];
    array_offsets_.resize(size + 1, end);
    std::visit([end](auto& v) { v.resize(end); }, values_);
    size_ = size;
    return;
  }
  const std::int64_t old_size = size_;
  std::visit(
      [&](auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        v.resize(size * tuple_size_);
        if constexpr (!std::is_same_v<T, std::string>) {
          if (defaults_.empty()) return;
          for (std::int64_t e = old_size; e < size; ++e) {
            for (int c = 0; c < tuple_size_; ++c) {
              const double d = defaults_[std::min<std::size_t>(c, defaults_.size() - 1)];
              v[e * tuple_size_ + c] = static_cast<T>(d);
            }
          }
        }
      },
      values_);
  size_ = size;
}

Attribute Attribute::gather(std::span<const std::int64_t> indices) const {
  Attribute result(name_, type_, tuple_size_, is_array_, 0);
  result.qualifier_ = qualifier_;
  result.defaults_ = defaults_;
  result.size_ = static_cast<std::int64_t>(indices.size());
  std::visit(
      [&](const auto& src) {
        using Vec = std::decay_t<decltype(src)>;
        Vec dst;
        if (is_array_) {
          std::vector<std::int64_t> offsets{0};
          offsets.reserve(indices.size() + 1);
          for (const std::int64_t i : indices) {
            HAIR_CHECK(i >= 0 && i < size_);
            dst.insert(dst.end(), src.begin() + array_offsets_[i],
                       src.begin() + array_offsets_[i + 1]);
            offsets.push_back(static_cast<std::int64_t>(dst.size()));
          }
          result.array_offsets_ = std::move(offsets);
        } else {
          dst.reserve(indices.size() * tuple_size_);
          for (const std::int64_t i : indices) {
            HAIR_CHECK(i >= 0 && i < size_);
            dst.insert(dst.end(), src.begin() + i * tuple_size_,
                       src.begin() + (i + 1) * tuple_size_);
          }
        }
        result.values_ = std::move(dst);
      },
      values_);
  return result;
}

bool Attribute::same_values(const Attribute& other) const {
  if (name_ != other.name_ || type_ != other.type_ || tuple_size_ != other.tuple_size_ ||
      is_array_ != other.is_array_ || size_ != other.size_ || qualifier_ != other.qualifier_) {
    return false;
  }
  if (is_array_ && array_offsets_ != other.array_offsets_) return false;
  return std::visit(
      [&](const auto& a) {
        using Vec = std::decay_t<decltype(a)>;
        return same_bits(a, std::get<Vec>(other.values_));
      },
      values_);
}

void AttributeSet::resize(std::int64_t size) {
  for (Attribute& a : attributes_) a.resize(size);
  size_ = size;
}

Attribute& AttributeSet::add(std::string name, AttrType type, int tuple_size, bool is_array) {
  HAIR_CHECK_MSG(!contains(name), "attribute '" << name << "' exists already");
  attributes_.emplace_back(std::move(name), type, tuple_size, is_array, size_);
  return attributes_.back();
}

Attribute& AttributeSet::add(Attribute attribute) {
  HAIR_CHECK_EQ(attribute.size(), size_);
  if (Attribute* existing = find_for_write(attribute.name())) {
    *existing = std::move(attribute);
    return *existing;
  }
  attributes_.push_back(std::move(attribute));
  return attributes_.back();
}

const Attribute* AttributeSet::find(std::string_view name) const {
  for (const Attribute& a : attributes_) {
    if (a.name() == name) return &a;
  }
  return nullptr;
}

Attribute* AttributeSet::find_for_write(std::string_view name) {
  for (Attribute& a : attributes_) {
    if (a.name() == name) return &a;
  }
  return nullptr;
}

bool AttributeSet::remove(std::string_view name) {
  const auto it = std::find_if(attributes_.begin(), attributes_.end(),
                               [&](const Attribute& a) { return a.name() == name; });
  if (it == attributes_.end()) return false;
  attributes_.erase(it);
  return true;
}

AttributeSet AttributeSet::gather(std::span<const std::int64_t> indices) const {
  AttributeSet result(static_cast<std::int64_t>(indices.size()));
  for (const Attribute& a : attributes_) result.attributes_.push_back(a.gather(indices));
  return result;
}

}  // namespace hair
