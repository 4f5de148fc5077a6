// Reading Houdini .geo / .bgeo / .bgeo.sc into Geometry. The document is first parsed into an
// hjson::Value tree (packed numeric arrays), then interpreted here. Every failure names the
// file and the element: attribute, primitive or vertex.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include "hair/io/file_util.h"
#include "hair/io/houdini.h"
#include "hjson.h"
#include "number_cast.h"
#include "scf.h"

namespace hair::io {
namespace {

using hjson::Numbers;
using hjson::Value;

class Reader {
 public:
  Reader(const std::filesystem::path& path, Warnings* warnings, std::size_t document_bytes)
      : path_(path), warnings_(warnings), max_elements_(64 * document_bytes + 4096) {}

  Geometry read(const Value& root);

 private:
  [[noreturn]] void fail(const std::string& what) const { throw IoError(path_, what); }
  void warn(const std::string& what) const {
    if (warnings_ != nullptr) warnings_->push_back(path_.string() + ": " + what);
  }

  const Value& need(const Value& block, std::string_view key, std::string_view where) const {
    const Value* v = block.find(key);
    if (v == nullptr) fail(std::string(where) + ": missing " + quote(key));
    return *v;
  }
  const Value* find_either(const Value& block, std::string_view a, std::string_view b) const {
    const Value* v = block.find(a);
    return v != nullptr ? v : block.find(b);
  }
  std::int64_t need_count(const Value& block, std::string_view key, std::string_view where) const {
    const Value& v = need(block, key, where);
    if (!v.is_int() || v.as_int() < 0 || v.as_int() > (std::int64_t{1} << 31) - 1) {
      fail(std::string(where) + ": " + quote(key) + " must be a count, got " +
           std::string(v.kind_name()));
    }
    return v.as_int();
  }
  std::string need_string(const Value& block, std::string_view key, std::string_view where) const {
    const Value& v = need(block, key, where);
    if (!v.is_string()) fail(std::string(where) + ": " + quote(key) + " must be a string");
    return v.as_string();
  }

  /// Copies `count` numbers starting at `first` of a sequence into `dst`.
  template <class T>
  void copy_numbers(const Value& seq, std::size_t first, std::size_t count, T* dst,
                    const std::string& where) const;
  template <class T>
  std::vector<T> numbers_of(const Value& seq, const std::string& where) const {
    if (!seq.is_sequence()) fail(where + ": expected an array of numbers");
    std::vector<T> out(seq.sequence_size());
    copy_numbers(seq, 0, out.size(), out.data(), where);
    return out;
  }
  std::vector<std::uint8_t> bools_of(const Value& seq, const std::string& where) const;

  /// Decodes a values block (tuples / arrays / rawpagedata) of `n` elements of `k` components.
  template <class T>
  std::vector<T> decode_values(const Value& block, std::int64_t n, int k,
                               const std::string& where) const;

  void read_attributes(const Value& list, AttrDomain domain, AttributeSet& r_set);
  void read_attribute(const Value& entry, AttrDomain domain, AttributeSet& r_set);
  void read_numeric(const Value& data, const std::string& name, const std::string& qualifier,
                    AttributeSet& r_set, const std::string& where);
  void read_string(const Value& data, const std::string& name, AttributeSet& r_set,
                   const std::string& where);
  void read_arraydata(const Value& data, const std::string& name, const std::string& qualifier,
                      bool strings, AttributeSet& r_set, const std::string& where);
  void read_indexpair(const Value& def, const Value& data, const std::string& name,
                      AttrDomain domain, std::int64_t n, const std::string& where);
  /// A numeric attribute of `n` elements of `k` components of `storage` from a values block.
  Attribute numeric_block(const Value& block, const std::string& name, const std::string& storage,
                          std::int64_t n, int k, const std::string& where) const;

  void read_primitives(const Value& list, std::int64_t vertex_count);
  void read_groups(const Value& list, AttrDomain domain, std::int64_t count);

  const std::filesystem::path& path_;
  Warnings* warnings_;
  /// Element counts above this cannot come from a real file of this size (even with every
  /// page constant); they are rejected before anything is allocated for them.
  std::size_t max_elements_;
  // Primitives as read: vertex lists (start + count for runs, explicit otherwise).
  struct PrimVertices {
    std::int64_t start = 0;
    std::int64_t count = 0;
    std::vector<std::int64_t> explicit_vertices;  // used when non-empty or when is_explicit
    bool is_explicit = false;
    bool closed = false;
  };
  std::vector<PrimVertices> prims_;
  Geometry geometry_;
};

/// `v` as a T: a real number stored into an integer must lie in its range (fits_integer).
template <class T, class V>
T number_as(V v, const std::string& where, std::size_t i) {
  if constexpr (std::is_integral_v<T> && std::is_floating_point_v<V>) {
    if (!fits_integer<T>(static_cast<double>(v))) {
      char text[32];
      std::snprintf(text, sizeof text, "%.9g", static_cast<double>(v));
      throw std::out_of_range(where + ": value " + std::to_string(i) + " (" + text +
                              ") is outside the range of its " + std::to_string(8 * sizeof(T)) +
                              "-bit integers");
    }
  }
  return static_cast<T>(v);
}

template <class T>
void Reader::copy_numbers(const Value& seq, std::size_t first, std::size_t count, T* dst,
                          const std::string& where) const {
  if (first + count > seq.sequence_size()) fail(where + ": fewer values than expected");
  try {
    if (seq.is_numbers()) {
      std::visit(
          [&](const auto& v) {
            for (std::size_t i = 0; i < count; ++i)
              dst[i] = number_as<T>(v[first + i], where, first + i);
          },
          seq.as_numbers().data);
      return;
    }
  } catch (const std::out_of_range& e) {
    fail(e.what());
  }
  const hjson::Array& items = seq.as_array();
  for (std::size_t i = 0; i < count; ++i) {
    const Value& item = items[first + i];
    if (item.is_int()) {
      dst[i] = static_cast<T>(item.as_int());
    } else if (item.is_real()) {
      try {
        dst[i] = number_as<T>(item.as_number(), where, first + i);
      } catch (const std::out_of_range& e) {
        fail(e.what());
      }
    } else if (item.is_bool()) {
      dst[i] = static_cast<T>(item.as_bool() ? 1 : 0);
    } else {
      fail(where + ": expected a number, got " + std::string(item.kind_name()));
    }
  }
}

std::vector<std::uint8_t> Reader::bools_of(const Value& seq, const std::string& where) const {
  return numbers_of<std::uint8_t>(seq, where);
}

template <class T>
std::vector<T> Reader::decode_values(const Value& block, std::int64_t n, int k,
                                     const std::string& where) const {
  std::vector<T> out;
  if (const Value* tuples = block.find("tuples")) {
    if (!tuples->is_sequence() || static_cast<std::int64_t>(tuples->sequence_size()) != n) {
      fail(where + ": 'tuples' holds " + std::to_string(tuples->sequence_size()) +
           " entries, expected " + std::to_string(n));
    }
    out.resize(static_cast<std::size_t>(n) * k);
    if (tuples->is_numbers()) {  // scalars written without the inner brackets
      if (k != 1) fail(where + ": 'tuples' entries must be arrays of " + std::to_string(k));
      copy_numbers(*tuples, 0, n, out.data(), where);
      return out;
    }
    const hjson::Array& items = tuples->as_array();
    for (std::int64_t e = 0; e < n; ++e) {
      const Value& t = items[e];
      if (t.is_number() && k == 1) {
        out[e] = static_cast<T>(t.as_number());
        continue;
      }
      if (!t.is_sequence() || static_cast<int>(t.sequence_size()) != k) {
        fail(where + ": element " + std::to_string(e) + " is not a tuple of " + std::to_string(k));
      }
      copy_numbers(t, 0, k, out.data() + e * k, where);
    }
    return out;
  }
  if (const Value* arrays = block.find("arrays")) {
    if (!arrays->is_array() || static_cast<int>(arrays->sequence_size()) != k) {
      fail(where + ": 'arrays' must hold one array per component (" + std::to_string(k) + ")");
    }
    for (int c = 0; c < k; ++c) {
      const Value& col = arrays->as_array()[c];
      if (!col.is_sequence() || static_cast<std::int64_t>(col.sequence_size()) != n) {
        fail(where + ": component " + std::to_string(c) + " holds " +
             std::to_string(col.sequence_size()) + " values, expected " + std::to_string(n));
      }
    }
    out.resize(static_cast<std::size_t>(n) * k);
    std::vector<T> column(n);
    for (int c = 0; c < k; ++c) {
      const Value& col = arrays->as_array()[c];
      copy_numbers(col, 0, n, column.data(), where);
      for (std::int64_t e = 0; e < n; ++e) out[e * k + c] = column[e];
    }
    return out;
  }
  if (const Value* raw = block.find("rawpagedata")) {
    if (!raw->is_sequence()) fail(where + ": 'rawpagedata' must be an array");
    std::int64_t page_size = 1024;
    if (const Value* ps = block.find("pagesize")) {
      if (!ps->is_int() || ps->as_int() <= 0) fail(where + ": bad 'pagesize'");
      page_size = ps->as_int();
    }
    std::vector<int> packing{k};
    if (const Value* pk = block.find("packing")) {
      packing = numbers_of<int>(*pk, where + " packing");
      if (packing.empty() ||
          std::any_of(packing.begin(), packing.end(), [](int p) { return p <= 0; }) ||
          std::accumulate(packing.begin(), packing.end(), 0) != k) {
        fail(where + ": 'packing' does not add up to the tuple size " + std::to_string(k));
      }
    }
    const std::int64_t pages = (n + page_size - 1) / page_size;
    std::vector<std::vector<std::uint8_t>> constant(packing.size());
    if (const Value* flags = block.find("constantpageflags")) {
      if (!flags->is_array() || flags->sequence_size() != packing.size()) {
        fail(where + ": 'constantpageflags' must hold one list per packing entry");
      }
      for (std::size_t j = 0; j < packing.size(); ++j) {
        constant[j] = bools_of(flags->as_array()[j], where + " constantpageflags");
        if (!constant[j].empty() && static_cast<std::int64_t>(constant[j].size()) != pages) {
          fail(where + ": 'constantpageflags' has " + std::to_string(constant[j].size()) +
               " pages, expected " + std::to_string(pages));
        }
      }
    }
    const std::size_t available = raw->sequence_size();
    // Count what the pages need before allocating anything, so a corrupt count cannot ask for
    // more memory than the data can fill.
    std::size_t needed = 0;
    for (std::int64_t page = 0; page < pages; ++page) {
      const std::int64_t m = std::min(page_size, n - page * page_size);
      for (std::size_t j = 0; j < packing.size(); ++j) {
        const bool is_constant = !constant[j].empty() && constant[j][page] != 0;
        needed += is_constant ? packing[j] : static_cast<std::size_t>(m) * packing[j];
      }
    }
    if (needed != available) {
      fail(where + ": 'rawpagedata' holds " + std::to_string(available) + " values, expected " +
           std::to_string(needed));
    }
    out.resize(static_cast<std::size_t>(n) * k);
    std::size_t cursor = 0;
    std::vector<T> scratch(
        static_cast<std::size_t>(std::min(page_size, std::max<std::int64_t>(n, 1))) * k);
    for (std::int64_t page = 0; page < pages; ++page) {
      const std::int64_t e0 = page * page_size;
      const std::int64_t m = std::min(page_size, n - e0);
      int c0 = 0;
      for (std::size_t j = 0; j < packing.size(); ++j) {
        const int kj = packing[j];
        const bool is_constant = !constant[j].empty() && constant[j][page] != 0;
        const std::size_t need_values = is_constant ? kj : static_cast<std::size_t>(m) * kj;
        if (cursor + need_values > available) {
          fail(where + ": 'rawpagedata' holds " + std::to_string(available) +
               " values, fewer than its pages need");
        }
        copy_numbers(*raw, cursor, need_values, scratch.data(), where);
        cursor += need_values;
        for (std::int64_t e = 0; e < m; ++e) {
          const T* src = is_constant ? scratch.data() : scratch.data() + e * kj;
          for (int c = 0; c < kj; ++c) out[(e0 + e) * k + c0 + c] = src[c];
        }
        c0 += kj;
      }
    }
    return out;
  }
  fail(where + ": values are neither 'tuples', 'arrays' nor 'rawpagedata'");
}

AttrType storage_type(const std::string& storage, bool& r_ok) {
  r_ok = true;
  if (storage == "fpreal32" || storage == "fpreal16") return AttrType::Float32;
  if (storage == "fpreal64") return AttrType::Float64;
  if (storage == "int32" || storage == "int16" || storage == "int8" || storage == "uint8" ||
      storage == "uint16") {
    return AttrType::Int32;
  }
  if (storage == "int64") return AttrType::Int64;
  r_ok = false;
  return AttrType::Float32;
}

void Reader::read_numeric(const Value& data, const std::string& name, const std::string& qualifier,
                          AttributeSet& r_set, const std::string& where) {
  const std::int64_t k = need_count(data, "size", where);
  if (k < 1 || k > 4096) fail(where + ": bad tuple size " + std::to_string(k));
  const std::string storage = need_string(data, "storage", where);
  bool ok = false;
  const AttrType type = storage_type(storage, ok);
  if (!ok) fail(where + ": unsupported storage " + quote(storage));
  const Value& values = need(data, "values", where);
  Attribute attr(name, type, static_cast<int>(k), false, r_set.size());
  attr.set_qualifier(qualifier);
  if (const Value* defaults = data.find("defaults")) {
    if (const Value* dv = defaults->find("values"))
      attr.set_defaults(numbers_of<double>(*dv, where));
  }
  const std::int64_t n = r_set.size();
  switch (type) {
    case AttrType::Float32:
      attr.set_values(decode_values<float>(values, n, int(k), where));
      break;
    case AttrType::Float64:
      attr.set_values(decode_values<double>(values, n, int(k), where));
      break;
    case AttrType::Int32:
      attr.set_values(decode_values<std::int32_t>(values, n, int(k), where));
      break;
    case AttrType::Int64:
      attr.set_values(decode_values<std::int64_t>(values, n, int(k), where));
      break;
    case AttrType::String:
      break;
  }
  r_set.add(std::move(attr));
}

void Reader::read_string(const Value& data, const std::string& name, AttributeSet& r_set,
                         const std::string& where) {
  const std::int64_t k = need_count(data, "size", where);
  if (k < 1 || k > 4096) fail(where + ": bad tuple size " + std::to_string(k));
  const Value& strings = need(data, "strings", where);
  std::vector<std::string> table;
  if (strings.is_array()) {
    for (const Value& s : strings.as_array()) {
      if (!s.is_string()) fail(where + ": 'strings' must hold strings");
      table.push_back(s.as_string());
    }
  } else if (!(strings.is_numbers() && strings.sequence_size() == 0)) {
    fail(where + ": 'strings' must be an array of strings");
  }
  const Value& indices = need(data, "indices", where);
  const std::int64_t n = r_set.size();
  const std::vector<std::int64_t> index = decode_values<std::int64_t>(indices, n, int(k), where);
  std::vector<std::string> values(index.size());
  for (std::size_t i = 0; i < index.size(); ++i) {
    if (index[i] < -1 || index[i] >= static_cast<std::int64_t>(table.size())) {
      fail(where + ": element " + std::to_string(i / k) + " names string " +
           std::to_string(index[i]) + " of " + std::to_string(table.size()));
    }
    if (index[i] >= 0) values[i] = table[index[i]];
  }
  Attribute attr(name, AttrType::String, static_cast<int>(k), false, n);
  attr.set_values(std::move(values));
  r_set.add(std::move(attr));
}

void Reader::read_arraydata(const Value& data, const std::string& name,
                            const std::string& qualifier, bool strings, AttributeSet& r_set,
                            const std::string& where) {
  const std::int64_t k = need_count(data, "size", where);
  if (k < 1 || k > 4096) fail(where + ": bad tuple size " + std::to_string(k));
  const std::string storage = need_string(data, "storage", where);
  const std::int64_t n = r_set.size();
  // Numeric arrays keep their numbers under "values"; string arrays keep a string table under
  // "strings" and per element an array of indices into it under "indices".
  const Value& values = need(data, strings ? "indices" : "values", where);
  if (!values.is_array() || static_cast<std::int64_t>(values.sequence_size()) != n) {
    fail(where + ": '" + (strings ? "indices" : "values") + "' must hold one array per element (" +
         std::to_string(n) + ")");
  }
  std::vector<std::int64_t> offsets{0};
  offsets.reserve(n + 1);
  for (const Value& e : values.as_array()) {
    if (!e.is_sequence()) fail(where + ": element arrays must be arrays");
    if (e.sequence_size() % k != 0) {
      fail(where + ": element " + std::to_string(offsets.size() - 1) + " holds " +
           std::to_string(e.sequence_size()) + " values, not a multiple of " + std::to_string(k));
    }
    offsets.push_back(offsets.back() + static_cast<std::int64_t>(e.sequence_size()));
  }
  const auto gather = [&](auto tag) {
    using T = decltype(tag);
    std::vector<T> flat(offsets.back());
    std::size_t at = 0;
    for (const Value& e : values.as_array()) {
      copy_numbers(e, 0, e.sequence_size(), flat.data() + at, where);
      at += e.sequence_size();
    }
    return flat;
  };
  const auto add = [&](auto flat) {
    using T = typename decltype(flat)::value_type;
    Attribute attr(name, attr_type_of<T>(), static_cast<int>(k), true, n);
    attr.set_qualifier(qualifier);
    attr.set_arrays(offsets, std::move(flat));
    r_set.add(std::move(attr));
  };
  if (strings) {
    std::vector<std::string> table;
    if (const Value* t = data.find("strings"); t != nullptr && t->is_array()) {
      for (const Value& x : t->as_array()) {
        if (!x.is_string()) fail(where + ": 'strings' must hold strings");
        table.push_back(x.as_string());
      }
    }
    const std::vector<std::int64_t> index = gather(std::int64_t{});
    std::vector<std::string> flat(index.size());
    for (std::size_t i = 0; i < index.size(); ++i) {
      if (index[i] < -1 || index[i] >= static_cast<std::int64_t>(table.size())) {
        fail(where + ": names string " + std::to_string(index[i]) + " of " +
             std::to_string(table.size()));
      }
      if (index[i] >= 0) flat[i] = table[index[i]];
    }
    add(std::move(flat));
    return;
  }
  bool ok = false;
  const AttrType type = storage_type(storage, ok);
  if (!ok) fail(where + ": unsupported storage " + quote(storage));
  switch (type) {
    case AttrType::Float32:
      add(gather(float{}));
      break;
    case AttrType::Float64:
      add(gather(double{}));
      break;
    case AttrType::Int32:
      add(gather(std::int32_t{}));
      break;
    case AttrType::Int64:
      add(gather(std::int64_t{}));
      break;
    case AttrType::String:
      break;
  }
}

void Reader::read_attribute(const Value& entry, AttrDomain domain, AttributeSet& r_set) {
  const std::string domain_where = std::string(domain_name(domain)) + " attribute";
  if (!entry.is_array() || entry.as_array().size() != 2) fail(domain_where + ": malformed entry");
  const Value& def = entry.as_array()[0];
  const Value& data = entry.as_array()[1];
  const std::string name = need_string(def, "name", domain_where);
  const std::string where = domain_where + " " + quote(name);
  const std::string type = need_string(def, "type", where);
  std::string qualifier;
  if (const Value* options = def.find("options")) {
    if (const Value* t = options->find("type")) {
      if (const Value* v = t->find("value"); v != nullptr && v->is_string())
        qualifier = v->as_string();
    }
  }
  if (r_set.contains(name)) fail(where + ": defined twice");
  if (type == "numeric") {
    read_numeric(data, name, qualifier, r_set, where);
  } else if (type == "string") {
    read_string(data, name, r_set, where);
  } else if (type == "arraydata") {
    read_arraydata(data, name, qualifier, false, r_set, where);
  } else if (type == "stringarray") {
    read_arraydata(data, name, qualifier, true, r_set, where);
  } else if (type == "indexpair") {
    read_indexpair(def, data, name, domain, r_set.size(), where);
  } else if (drop_unknown_attributes()) {
    warn(where + " has type " + quote(type) + ", which hairdeform does not read; dropped");
  } else {
    fail(where + " has type " + quote(type) +
         ", which hairdeform does not read (--drop-unknown-attributes drops it)");
  }
}

Attribute Reader::numeric_block(const Value& block, const std::string& name,
                                const std::string& storage, std::int64_t n, int k,
                                const std::string& where) const {
  bool ok = false;
  const AttrType type = storage_type(storage, ok);
  if (!ok) fail(where + ": unsupported storage " + quote(storage));
  Attribute attr(name, type, k, false, n);
  switch (type) {
    case AttrType::Float32:
      attr.set_values(decode_values<float>(block, n, k, where));
      break;
    case AttrType::Float64:
      attr.set_values(decode_values<double>(block, n, k, where));
      break;
    case AttrType::Int32:
      attr.set_values(decode_values<std::int32_t>(block, n, k, where));
      break;
    case AttrType::Int64:
      attr.set_values(decode_values<std::int64_t>(block, n, k, where));
      break;
    case AttrType::String:
      break;
  }
  return attr;
}

// An indexpair attribute: a definition with "idefault"/"vdefault", "istorage"/"vstorage",
// "vsize" and "entries"; the indices as one paged block of `entries` components ("index");
// the values as one block per entry ("value"); and the objects the indices name
// ("objectsets": one set of "entries" objects, each property a list of per-component arrays).
void Reader::read_indexpair(const Value& def, const Value& data, const std::string& name,
                            AttrDomain domain, std::int64_t n, const std::string& where) {
  IndexPairAttribute a;
  a.domain = domain;
  a.name = name;
  if (const Value* scope = def.find("scope"); scope != nullptr && scope->is_string()) {
    a.scope = scope->as_string();
  }
  const std::int64_t entries = need_count(data, "entries", where);
  const std::int64_t vsize = need_count(data, "vsize", where);
  if (entries < 1 || entries > 4096) fail(where + ": bad entry count " + std::to_string(entries));
  if (vsize < 1 || vsize > 4096) fail(where + ": bad value size " + std::to_string(vsize));
  a.entries = static_cast<int>(entries);
  a.value_size = static_cast<int>(vsize);
  const auto single_default = [&](const char* key) {
    const Value& block = need(data, key, where);
    const std::vector<double> v =
        numbers_of<double>(need(block, "values", where), where + " " + key);
    if (v.size() != 1) fail(where + ": '" + key + "' must hold one value");
    return v[0];
  };
  a.index_default = static_cast<std::int64_t>(single_default("idefault"));
  a.value_default = single_default("vdefault");
  const std::string istorage = need_string(data, "istorage", where);
  const std::string vstorage = need_string(data, "vstorage", where);
  if (istorage != "int32" && istorage != "int64")
    fail(where + ": index storage " + quote(istorage));
  if (vstorage != "fpreal32" && vstorage != "fpreal64")
    fail(where + ": value storage " + quote(vstorage));
  a.index =
      numeric_block(need(data, "index", where), name, istorage, n, a.entries, where + " index");

  const Value& value = need(data, "value", where);
  if (!value.is_array() || static_cast<std::int64_t>(value.sequence_size()) != entries) {
    fail(where + ": 'value' must hold one block per entry (" + std::to_string(entries) + ")");
  }
  a.value = Attribute(name, vstorage == "fpreal64" ? AttrType::Float64 : AttrType::Float32,
                      a.entries * a.value_size, false, n);
  const auto interleave = [&](auto tag) {
    using T = decltype(tag);
    std::vector<T> all(static_cast<std::size_t>(n) * a.entries * a.value_size);
    for (int e = 0; e < a.entries; ++e) {
      const Value& block = value.as_array()[e];
      const std::string at = where + " value " + std::to_string(e);
      const std::vector<T> one = decode_values<T>(block, n, a.value_size, at);
      for (std::int64_t i = 0; i < n; ++i) {
        for (int c = 0; c < a.value_size; ++c) {
          all[(i * a.entries + e) * a.value_size + c] = one[i * a.value_size + c];
        }
      }
    }
    a.value.set_values(std::move(all));
  };
  if (vstorage == "fpreal64") {
    interleave(double{});
  } else {
    interleave(float{});
  }

  const Value& sets = need(data, "objectsets", where);
  if (!sets.is_array() || sets.sequence_size() != 1) {
    fail(where + ": expected one object set, found " + std::to_string(sets.sequence_size()));
  }
  const Value& set = sets.as_array()[0];
  a.objects = need_count(set, "entries", where + " object set");
  if (static_cast<std::size_t>(a.objects) > max_elements_)
    fail(where + ": implausible object count");
  const Value& properties = need(set, "properties", where + " object set");
  if (!properties.is_array()) fail(where + ": object set properties must be a list");
  for (const Value& prop : properties.as_array()) {
    const std::string pname = need_string(prop, "name", where + " property");
    const std::string pwhere = where + " property " + quote(pname);
    const std::string storage = need_string(prop, "storage", pwhere);
    const std::int64_t k = need_count(prop, "size", pwhere);
    if (k < 1 || k > 4096) fail(pwhere + ": bad tuple size " + std::to_string(k));
    const Value& columns = need(prop, "value", pwhere);
    if (!columns.is_array() || static_cast<std::int64_t>(columns.sequence_size()) != k) {
      fail(pwhere + ": 'value' must hold one array per component (" + std::to_string(k) + ")");
    }
    for (const Value& column : columns.as_array()) {
      if (!column.is_sequence() || static_cast<std::int64_t>(column.sequence_size()) != a.objects) {
        fail(pwhere + ": a component must hold one value per object (" + std::to_string(a.objects) +
             ")");
      }
    }
    const Value* defaults = prop.find("defaults");
    IndexPairProperty p;
    if (storage == "string") {
      std::vector<std::string> values(static_cast<std::size_t>(a.objects * k));
      for (std::int64_t c = 0; c < k; ++c) {
        const Value& column = columns.as_array()[c];
        if (!column.is_array()) fail(pwhere + ": expected strings");
        for (std::int64_t o = 0; o < a.objects; ++o) {
          const Value& x = column.as_array()[o];
          if (!x.is_string()) fail(pwhere + ": expected strings");
          values[o * k + c] = x.as_string();
        }
      }
      if (defaults != nullptr && defaults->is_array()) {
        for (const Value& d : defaults->as_array()) {
          if (!d.is_string()) fail(pwhere + ": string defaults must be strings");
          p.string_defaults.push_back(d.as_string());
        }
      }
      p.values = Attribute(pname, AttrType::String, static_cast<int>(k), false, a.objects);
      p.values.set_values(std::move(values));
    } else {
      bool ok = false;
      const AttrType type = storage_type(storage, ok);
      if (!ok) fail(pwhere + ": unsupported storage '" + storage + "'");
      p.values = Attribute(pname, type, static_cast<int>(k), false, a.objects);
      const auto gather = [&](auto tag) {
        using T = decltype(tag);
        std::vector<T> values(static_cast<std::size_t>(a.objects * k));
        std::vector<T> column_values(static_cast<std::size_t>(a.objects));
        for (std::int64_t c = 0; c < k; ++c) {
          copy_numbers(columns.as_array()[c], 0, column_values.size(), column_values.data(),
                       pwhere);
          for (std::int64_t o = 0; o < a.objects; ++o) values[o * k + c] = column_values[o];
        }
        p.values.set_values(std::move(values));
      };
      switch (type) {
        case AttrType::Float32:
          gather(float{});
          break;
        case AttrType::Float64:
          gather(double{});
          break;
        case AttrType::Int32:
          gather(std::int32_t{});
          break;
        case AttrType::Int64:
          gather(std::int64_t{});
          break;
        case AttrType::String:
          break;
      }
      if (defaults != nullptr)
        p.values.set_defaults(numbers_of<double>(*defaults, pwhere + " defaults"));
    }
    a.properties.push_back(std::move(p));
  }
  for (const IndexPairAttribute& other : geometry_.index_pairs) {
    if (other.domain == domain && other.name == name) fail(where + ": defined twice");
  }
  geometry_.index_pairs.push_back(std::move(a));
}

void Reader::read_attributes(const Value& list, AttrDomain domain, AttributeSet& r_set) {
  if (!list.is_array()) {
    if (list.sequence_size() == 0) return;
    fail(std::string(domain_name(domain)) + " attributes: expected a list");
  }
  for (const Value& entry : list.as_array()) read_attribute(entry, domain, r_set);
}

void Reader::read_primitives(const Value& list, std::int64_t vertex_count) {
  if (!list.is_array()) {
    if (list.sequence_size() == 0) return;
    fail("primitives: expected a list");
  }
  const auto add_run = [&](std::int64_t start, const std::vector<std::int64_t>& counts, bool closed,
                           const std::string& where) {
    std::int64_t at = start;
    for (const std::int64_t c : counts) {
      if (c < 0) fail(where + ": negative vertex count");
      PrimVertices p;
      p.start = at;
      p.count = c;
      p.closed = closed;
      at += c;
      if (at > vertex_count)
        fail(where + ": uses vertices past the vertex count " + std::to_string(vertex_count));
      prims_.push_back(std::move(p));
    }
  };
  const auto add_explicit = [&](const Value& vertices, bool closed, const std::string& where) {
    PrimVertices p;
    p.is_explicit = true;
    p.explicit_vertices = numbers_of<std::int64_t>(vertices, where + " vertex");
    for (const std::int64_t v : p.explicit_vertices) {
      if (v < 0 || v >= vertex_count)
        fail(where + ": vertex " + std::to_string(v) + " out of range");
    }
    p.count = static_cast<std::int64_t>(p.explicit_vertices.size());
    p.closed = closed;
    prims_.push_back(std::move(p));
  };

  for (const Value& entry : list.as_array()) {
    const std::string where = "primitive " + std::to_string(prims_.size());
    if (!entry.is_array() || entry.as_array().size() != 2) fail(where + ": malformed entry");
    const Value& head = entry.as_array()[0];
    const Value& body = entry.as_array()[1];
    const std::string type = need_string(head, "type", where);
    if (type == "PolygonCurve_run" || type == "c_r" || type == "Polygon_run" || type == "p_r") {
      const bool closed = type == "Polygon_run" || type == "p_r";
      const Value* start = find_either(body, "startvertex", "s_v");
      const Value* count = find_either(body, "nprimitives", "n_p");
      if (start == nullptr || !start->is_int() || start->as_int() < 0)
        fail(where + ": bad 'startvertex'");
      std::vector<std::int64_t> counts;
      if (const Value* rle = find_either(body, "nvertices_rle", "r_v")) {
        const auto pairs = numbers_of<std::int64_t>(*rle, where + " nvertices_rle");
        if (pairs.size() % 2 != 0) fail(where + ": 'nvertices_rle' must hold count/repeat pairs");
        for (std::size_t i = 0; i < pairs.size(); i += 2) {
          if (pairs[i + 1] < 0 || pairs[i + 1] > vertex_count + 1)
            fail(where + ": bad repeat count");
          counts.insert(counts.end(), pairs[i + 1], pairs[i]);
        }
      } else if (const Value* nv = find_either(body, "nvertices", "n_v")) {
        counts = numbers_of<std::int64_t>(*nv, where + " nvertices");
      } else {
        fail(where + ": run has neither 'nvertices_rle' nor 'nvertices'");
      }
      if (count != nullptr &&
          (!count->is_int() || count->as_int() != static_cast<std::int64_t>(counts.size()))) {
        fail(where + ": 'nprimitives' disagrees with the vertex counts");
      }
      add_run(start->as_int(), counts, closed, where);
    } else if (type == "run") {
      const std::string runtype = need_string(head, "runtype", where);
      if (runtype != "Poly") {
        fail(where + ": run of " + quote(runtype) +
             " primitives is not supported (only polygons and polylines)");
      }
      std::vector<std::string> fields;
      if (const Value* vf = head.find("varyingfields"); vf != nullptr && vf->is_array()) {
        for (const Value& f : vf->as_array()) fields.push_back(f.is_string() ? f.as_string() : "");
      }
      bool uniform_closed = false;
      if (const Value* uf = head.find("uniformfields")) {
        if (const Value* c = uf->find("closed"); c != nullptr && c->is_bool())
          uniform_closed = c->as_bool();
      }
      if (!body.is_array()) fail(where + ": run data must be a list");
      for (const Value& prim : body.as_array()) {
        const std::string pwhere = "primitive " + std::to_string(prims_.size());
        if (!prim.is_array() || prim.as_array().size() != fields.size())
          fail(pwhere + ": malformed run entry");
        bool closed = uniform_closed;
        const Value* vertices = nullptr;
        for (std::size_t f = 0; f < fields.size(); ++f) {
          if (fields[f] == "vertex") vertices = &prim.as_array()[f];
          if (fields[f] == "closed" && prim.as_array()[f].is_bool())
            closed = prim.as_array()[f].as_bool();
        }
        if (vertices == nullptr) fail(pwhere + ": run entry without vertices");
        add_explicit(*vertices, closed, pwhere);
      }
    } else if (type == "Poly" || type == "Polygon") {
      bool closed = true;
      if (const Value* c = body.find("closed"); c != nullptr && c->is_bool()) closed = c->as_bool();
      add_explicit(need(body, "vertex", where), closed, where);
    } else {
      fail(where + " is of type " + quote(type) +
           ", which hairdeform does not support (only polygons and polylines)");
    }
  }
}

void Reader::read_groups(const Value& list, AttrDomain domain, std::int64_t count) {
  if (!list.is_array()) return;
  for (const Value& entry : list.as_array()) {
    if (!entry.is_array() || entry.as_array().size() != 2) {
      warn(std::string(domain_name(domain)) + " group: malformed entry; skipped");
      continue;
    }
    const Value* name = entry.as_array()[0].find("name");
    const std::string group_name = name != nullptr && name->is_string() ? name->as_string() : "?";
    const std::string where = std::string(domain_name(domain)) + " group " + quote(group_name);
    const Value* selection = entry.as_array()[1].find("selection");
    Group g{domain, group_name, std::vector<std::uint8_t>(count, 0)};
    bool parsed = false;
    if (selection != nullptr) {
      if (const Value* unordered = selection->find("unordered")) {
        if (const Value* rle = unordered->find("boolRLE")) {
          std::int64_t at = 0;
          if (rle->is_array()) {
            const hjson::Array& items = rle->as_array();
            parsed = items.size() % 2 == 0;
            for (std::size_t i = 0; parsed && i < items.size(); i += 2) {
              if (!items[i].is_int() || !(items[i + 1].is_bool() || items[i + 1].is_int())) {
                parsed = false;
                break;
              }
              const std::int64_t n = items[i].as_int();
              const bool on =
                  items[i + 1].is_bool() ? items[i + 1].as_bool() : items[i + 1].as_int() != 0;
              if (n < 0 || at + n > count) {
                parsed = false;
                break;
              }
              std::fill_n(g.members.begin() + at, n, on ? 1 : 0);
              at += n;
            }
          } else if (rle->is_numbers()) {
            const auto v = numbers_of<std::int64_t>(*rle, where);
            parsed = v.size() % 2 == 0;
            for (std::size_t i = 0; parsed && i < v.size(); i += 2) {
              if (v[i] < 0 || at + v[i] > count) {
                parsed = false;
                break;
              }
              std::fill_n(g.members.begin() + at, v[i], v[i + 1] ? 1 : 0);
              at += v[i];
            }
          }
        } else if (const Value* i8 = unordered->find("i8")) {
          const auto v = numbers_of<std::int64_t>(*i8, where);
          parsed = static_cast<std::int64_t>(v.size()) == count;
          for (std::size_t i = 0; parsed && i < v.size(); ++i) g.members[i] = v[i] != 0;
        }
      } else if (const Value* ordered = selection->find("ordered")) {
        const auto v = numbers_of<std::int64_t>(*ordered, where);
        parsed = true;
        for (const std::int64_t i : v) {
          if (i < 0 || i >= count) {
            parsed = false;
            break;
          }
          g.members[i] = 1;
        }
        if (parsed) warn(where + ": the order of an ordered group is not kept");
      }
    }
    if (!parsed) {
      warn(where + ": selection layout not understood; skipped");
      continue;
    }
    geometry_.groups.push_back(std::move(g));
  }
}

Geometry Reader::read(const Value& root) {
  if (!root.is_array())
    fail("not a Houdini geometry file (top level is " + std::string(root.kind_name()) + ")");
  const std::int64_t point_count = need_count(root, "pointcount", "file");
  const std::int64_t vertex_count = need_count(root, "vertexcount", "file");
  const std::int64_t prim_count = need_count(root, "primitivecount", "file");
  for (const auto& [key, count] :
       {std::pair{"pointcount", point_count}, std::pair{"vertexcount", vertex_count},
        std::pair{"primitivecount", prim_count}}) {
    if (static_cast<std::size_t>(count) > max_elements_) {
      fail(std::string("'") + key + "' " + std::to_string(count) +
           " is implausible for a file of this size (corrupt header?)");
    }
  }

  std::vector<std::int64_t> vertex_points;
  if (const Value* topology = root.find("topology")) {
    const Value* pointref = topology->find("pointref");
    const Value* indices = pointref != nullptr ? pointref->find("indices") : nullptr;
    if (indices == nullptr) {
      if (vertex_count > 0) fail("topology: missing 'pointref' indices");
    } else {
      vertex_points = numbers_of<std::int64_t>(*indices, "topology indices");
    }
  } else if (vertex_count > 0) {
    fail("missing 'topology'");
  }
  if (static_cast<std::int64_t>(vertex_points.size()) != vertex_count) {
    fail("topology holds " + std::to_string(vertex_points.size()) + " vertices, 'vertexcount' is " +
         std::to_string(vertex_count));
  }
  for (std::size_t v = 0; v < vertex_points.size(); ++v) {
    if (vertex_points[v] < 0 || vertex_points[v] >= point_count) {
      fail("vertex " + std::to_string(v) + " names point " + std::to_string(vertex_points[v]) +
           " of " + std::to_string(point_count));
    }
  }

  geometry_.points = AttributeSet(point_count);
  AttributeSet vertex_attrs(vertex_count);
  geometry_.prims = AttributeSet(prim_count);
  if (const Value* attributes = root.find("attributes")) {
    if (const Value* a = attributes->find("pointattributes"))
      read_attributes(*a, AttrDomain::Point, geometry_.points);
    if (const Value* a = attributes->find("vertexattributes"))
      read_attributes(*a, AttrDomain::Vertex, vertex_attrs);
    if (const Value* a = attributes->find("primitiveattributes"))
      read_attributes(*a, AttrDomain::Primitive, geometry_.prims);
    if (const Value* a = attributes->find("globalattributes"))
      read_attributes(*a, AttrDomain::Detail, geometry_.detail);
  }

  if (const Value* primitives = root.find("primitives")) read_primitives(*primitives, vertex_count);
  if (static_cast<std::int64_t>(prims_.size()) != prim_count) {
    fail("file lists " + std::to_string(prims_.size()) + " primitives, 'primitivecount' is " +
         std::to_string(prim_count));
  }

  // Lay vertices out primitive after primitive (the canonical order); most files already are.
  std::vector<std::int64_t> order;
  order.reserve(vertex_count);
  bool in_order = true;
  for (const PrimVertices& p : prims_) {
    for (std::int64_t i = 0; i < p.count; ++i) {
      const std::int64_t v = p.is_explicit ? p.explicit_vertices[i] : p.start + i;
      in_order = in_order && v == static_cast<std::int64_t>(order.size());
      order.push_back(v);
    }
  }
  if (!in_order || static_cast<std::int64_t>(order.size()) != vertex_count) {
    std::vector<std::uint8_t> used(vertex_count, 0);
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (used[order[i]]) fail("vertex " + std::to_string(order[i]) + " is used by two primitives");
      used[order[i]] = 1;
    }
    if (static_cast<std::int64_t>(order.size()) != vertex_count) {
      warn(std::to_string(vertex_count - static_cast<std::int64_t>(order.size())) +
           " vertices belong to no primitive; dropped");
    }
  }
  geometry_.prim_offsets.assign(1, 0);
  for (const PrimVertices& p : prims_) {
    geometry_.prim_offsets.push_back(geometry_.prim_offsets.back() + static_cast<int>(p.count));
    geometry_.prim_closed.push_back(p.closed ? 1 : 0);
  }
  geometry_.vertex_points.resize(order.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    geometry_.vertex_points[i] = static_cast<int>(vertex_points[order[i]]);
  const bool vertex_identity = in_order && static_cast<std::int64_t>(order.size()) == vertex_count;
  geometry_.vertices = vertex_identity ? std::move(vertex_attrs) : vertex_attrs.gather(order);
  if (!vertex_identity) {
    for (IndexPairAttribute& a : geometry_.index_pairs) {
      if (a.domain != AttrDomain::Vertex) continue;
      a.index = a.index.gather(order);
      a.value = a.value.gather(order);
    }
  }

  if (const Value* g = root.find("pointgroups")) read_groups(*g, AttrDomain::Point, point_count);
  if (const Value* g = root.find("primitivegroups"))
    read_groups(*g, AttrDomain::Primitive, prim_count);
  if (const Value* g = root.find("vertexgroups")) {
    if (vertex_identity) {
      read_groups(*g, AttrDomain::Vertex, vertex_count);
    } else if (g->sequence_size() > 0) {
      warn("vertex groups of re-ordered vertices are not read; skipped");
    }
  }
  if (const Value* g = root.find("edgegroups"); g != nullptr && g->sequence_size() > 0) {
    warn(std::to_string(g->sequence_size()) + " edge group(s) are not read; skipped");
  }
  validate_geometry(geometry_, path_);
  return std::move(geometry_);
}

}  // namespace

Geometry read_houdini_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings) {
  std::vector<std::uint8_t> expanded;
  std::span<const std::uint8_t> json = bytes;
  if (scf::is_scf(bytes)) {
    try {
      expanded = scf::decompress(bytes);
    } catch (const scf::CorruptError& e) {
      throw IoError(path, std::string("bad .sc container: ") + e.what());
    }
    json = expanded;
  }
  if (json.empty()) throw IoError(path, "file is empty");
  hjson::Value root;
  try {
    root = hjson::is_binary(json) ? hjson::parse_binary(json) : hjson::parse_ascii(json);
  } catch (const hjson::ParseError& e) {
    throw IoError(path, (scf::is_scf(bytes) ? "decompressed byte " : "byte ") +
                            std::to_string(e.offset) + ": " + e.message);
  }
  return Reader(path, r_warnings, json.size()).read(root);
}

namespace {
std::atomic<bool> drop_unknown{false};
}  // namespace

void set_drop_unknown_attributes(bool drop) { drop_unknown = drop; }
bool drop_unknown_attributes() { return drop_unknown; }

Geometry read_houdini(const std::filesystem::path& path, Warnings* r_warnings) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  return read_houdini_bytes(bytes, path, r_warnings);
}

}  // namespace hair::io
