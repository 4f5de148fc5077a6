// The `hairdeform` Python module (nanobind): files, curves and the node, with NumPy arrays that
// are views on the library's own buffers. Arrays passed in must already have the library's
// dtype and layout; nothing is converted behind the caller's back (a wrong array is a TypeError
// naming the argument).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "hair/check.h"
#include "hair/io/error.h"
#include "hair/io/formats.h"
#include "hair/io/geometry.h"
#include "hair/io/params_io.h"
#include "hair/node.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace hair::python {
namespace {

using FloatArray = nb::ndarray<nb::numpy, float>;
using IntArray = nb::ndarray<nb::numpy, std::int32_t>;
/// Any writable array: dtype and shape are checked here so that the error names the argument.
using AnyWritableArray = nb::ndarray<>;

PyObject* g_input_error = nullptr;
PyObject* g_parameter_error = nullptr;

std::string dtype_name(const nb::dlpack::dtype& d) {
  const char* kind = d.code == uint8_t(nb::dlpack::dtype_code::Float)  ? "float"
                     : d.code == uint8_t(nb::dlpack::dtype_code::Int)  ? "int"
                     : d.code == uint8_t(nb::dlpack::dtype_code::UInt) ? "uint"
                                                                       : "other";
  return std::string(kind) + std::to_string(d.bits);
}

template <typename Array>
std::string shape_text(const Array& a) {
  std::string s = "(";
  for (std::size_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

template <typename Array>
bool c_contiguous(const Array& a) {
  std::int64_t expected = 1;
  for (std::size_t i = a.ndim(); i-- > 0;) {
    if (a.shape(i) != 1 && a.stride(i) != expected) return false;
    expected *= static_cast<std::int64_t>(a.shape(i));
  }
  return true;
}

/// Checks that `a` is a C-contiguous array of `T` with `columns` columns (0: one dimension) and,
/// when `rows` >= 0, that many rows. Throws TypeError naming `arg` and what was expected.
template <typename T, typename Array>
void check_array(const Array& a, const char* arg, int columns, std::int64_t rows) {
  const nb::dlpack::dtype want = nb::dtype<T>();
  const std::string expected_shape =
      columns == 0 ? "(" + (rows >= 0 ? std::to_string(rows) : std::string("N")) + ",)"
                   : "(" + (rows >= 0 ? std::to_string(rows) : std::string("N")) + ", " +
                         std::to_string(columns) + ")";
  const std::string expected = dtype_name(want) + " C-contiguous array of shape " + expected_shape;
  const auto fail = [&](const std::string& got) {
    throw nb::type_error((std::string(arg) + ": expected a " + expected + ", got " + got).c_str());
  };
  if (a.dtype() != want) fail(dtype_name(a.dtype()) + " array of shape " + shape_text(a));
  const std::size_t ndim = columns == 0 ? 1 : 2;
  if (a.ndim() != ndim || (columns != 0 && a.shape(1) != std::size_t(columns)) ||
      (rows >= 0 && a.shape(0) != std::size_t(rows))) {
    fail("shape " + shape_text(a));
  }
  if (!c_contiguous(a)) fail("a non-contiguous array");
}

/// The (n, 3) float32 view of `points`, kept alive by `owner`.
FloatArray points_view(Vec3f* points, std::size_t n, nb::handle owner) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  return FloatArray(reinterpret_cast<float*>(points), {n, std::size_t(3)}, owner);
}

/// A read-only int32 view of `values`, kept alive by `owner`.
nb::object readonly_ints(std::span<const int> values, nb::handle owner) {
  nb::object a = nb::cast(IntArray(const_cast<int*>(values.data()), {values.size()}, owner));
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// An attribute's values for Python: a NumPy view (numeric), a list of str, or for array
/// attributes a list of per-element arrays (copies).
nb::object attribute_values(const Attribute& a, nb::handle owner) {
  if (a.is_array()) {
    // Arrays per element: a list of NumPy arrays (copies; array attributes are rare and small).
    nb::list out;
    const auto offsets = a.array_offsets();
    visit_numeric(a, [&](auto values) {
      using T = typename std::remove_cv_t<typename decltype(values)::element_type>;
      if constexpr (std::is_same_v<T, std::string>) {
        for (std::size_t e = 0; e + 1 < offsets.size(); ++e) {
          nb::list item;
          for (std::int64_t i = offsets[e]; i < offsets[e + 1]; ++i) item.append(values[i]);
          out.append(item);
        }
      } else {
        for (std::size_t e = 0; e + 1 < offsets.size(); ++e) {
          const std::size_t n = std::size_t(offsets[e + 1] - offsets[e]) * a.tuple_size();
          T* copy = new T[n];
          std::memcpy(copy, values.data() + offsets[e] * a.tuple_size(), n * sizeof(T));
          nb::capsule free_copy(copy, [](void* p) noexcept { delete[] static_cast<T*>(p); });
          out.append(nb::ndarray<nb::numpy, T>(copy, {n}, free_copy));
        }
      }
    });
    return out;
  }
  if (a.type() == AttrType::String) {
    nb::list out;
    for (const std::string& s : a.values<std::string>()) out.append(s);
    return out;
  }
  nb::object result;
  const std::size_t rows = std::size_t(a.size());
  const std::size_t tuple = std::size_t(a.tuple_size());
  const auto view = [&](auto* data) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(data)>>;
    if (tuple == 1)
      result = nb::cast(nb::ndarray<nb::numpy, T>(const_cast<T*>(data), {rows}, owner));
    else
      result = nb::cast(nb::ndarray<nb::numpy, T>(const_cast<T*>(data), {rows, tuple}, owner));
  };
  switch (a.type()) {
    case AttrType::Float32:
      view(a.values<float>().data());
      break;
    case AttrType::Float64:
      view(a.values<double>().data());
      break;
    case AttrType::Int32:
      view(a.values<std::int32_t>().data());
      break;
    case AttrType::Int64:
      view(a.values<std::int64_t>().data());
      break;
    case AttrType::String:
      break;
  }
  return result;
}

nb::dict attributes_dict(const AttributeSet& set, nb::handle owner, bool skip_p) {
  nb::dict out;
  for (const Attribute& a : set.all()) {
    if (skip_p && a.name() == "P") continue;
    out[a.name().c_str()] = attribute_values(a, owner);
  }
  return out;
}

/// Adds `values` (a NumPy array of one of the library's dtypes, or a list of str) as attribute
/// `name` on `set` of `size` elements. The values are copied into the attribute.
void add_attribute(AttributeSet& set, const std::string& domain, const std::string& name,
                   nb::handle values, std::int64_t size) {
  const std::string arg = domain + "['" + name + "']";
  if (nb::isinstance<nb::list>(values) || nb::isinstance<nb::tuple>(values)) {
    std::vector<std::string> strings;
    for (nb::handle item : values) {
      if (!nb::isinstance<nb::str>(item))
        throw nb::type_error((arg + ": a list must hold str (string attribute)").c_str());
      strings.push_back(nb::cast<std::string>(item));
    }
    if (std::int64_t(strings.size()) != size)
      throw nb::type_error((arg + ": expected " + std::to_string(size) + " strings, got " +
                            std::to_string(strings.size()))
                               .c_str());
    set.add(name, AttrType::String, 1).set_values(std::move(strings));
    return;
  }
  nb::ndarray<nb::ro> a;
  if (!nb::try_cast(values, a))
    throw nb::type_error((arg + ": expected a NumPy array or a list of str").c_str());
  const int tuple = a.ndim() == 2 ? int(a.shape(1)) : 1;
  const auto copy = [&](auto tag) {
    using T = decltype(tag);
    check_array<T>(a, arg.c_str(), a.ndim() == 2 ? tuple : 0, size);
    const T* data = static_cast<const T*>(a.data());
    set.add(name, attr_type_of<T>(), tuple)
        .set_values(std::vector<T>(data, data + std::size_t(size) * tuple));
  };
  const nb::dlpack::dtype d = a.dtype();
  if (d == nb::dtype<float>())
    copy(float{});
  else if (d == nb::dtype<double>())
    copy(double{});
  else if (d == nb::dtype<std::int32_t>())
    copy(std::int32_t{});
  else if (d == nb::dtype<std::int64_t>())
    copy(std::int64_t{});
  else
    throw nb::type_error(
        (arg + ": expected float32, float64, int32 or int64 values, got " + dtype_name(d)).c_str());
}

CurveSet make_curves(const nb::ndarray<nb::ro>& offsets, const nb::ndarray<nb::ro>& positions,
                     const std::optional<nb::dict>& point, const std::optional<nb::dict>& prim,
                     const std::optional<nb::dict>& detail) {
  check_array<std::int32_t>(offsets, "offsets", 0, -1);
  const std::size_t n = offsets.shape(0);
  if (n == 0) throw nb::value_error("offsets: needs at least one entry (0)");
  const std::int32_t* o = static_cast<const std::int32_t*>(offsets.data());
  if (o[0] != 0) throw nb::value_error("offsets: the first entry must be 0");
  std::vector<int> counts(n - 1);
  for (std::size_t c = 0; c + 1 < n; ++c) {
    if (o[c + 1] < o[c])
      throw nb::value_error(("offsets: decreasing at curve " + std::to_string(c)).c_str());
    counts[c] = o[c + 1] - o[c];
  }
  check_array<float>(positions, "positions", 3, o[n - 1]);
  CurveSet curves(counts);
  std::memcpy(curves.positions_for_write().data(), positions.data(),
              std::size_t(o[n - 1]) * sizeof(Vec3f));
  const auto add_all = [&](const std::optional<nb::dict>& d, const char* domain, AttributeSet& set,
                           std::int64_t size) {
    if (!d) return;
    for (auto [key, value] : *d) {
      const std::string name = nb::cast<std::string>(key);
      if (name == "P") throw nb::value_error("point['P']: pass the positions as `positions`");
      add_attribute(set, domain, name, value, size);
    }
  };
  add_all(point, "point", curves.point_attributes(), curves.points_num());
  add_all(prim, "prim", curves.curve_attributes(), curves.curves_num());
  add_all(detail, "detail", curves.detail_attributes(), 1);
  return curves;
}

Params params_from_kwargs(const nb::kwargs& kwargs) {
  // One keyword at a time, each range-checked as it is applied, so that the error names it as
  // the command line names a --set: "Deformer(max_guides=0): parameter 'max_guides' ...".
  Params params;
  nb::object json = nb::module_::import_("json");
  for (auto [key, value] : kwargs) {
    const std::string name = nb::cast<std::string>(key);
    const std::string source =
        "Deformer(" + name + "=" + nb::cast<std::string>(nb::repr(value)) + ")";
    nb::dict one;
    one[key] = value;
    std::string text;
    try {
      text = nb::cast<std::string>(json.attr("dumps")(one, "allow_nan"_a = false));
    } catch (const nb::python_error&) {
      throw io::ParamError(source + ": parameter '" + name +
                           "' must be a finite number, a bool, a str or a list of int");
    }
    io::apply_params_json(text, source, params);
    if (const std::string error = validate(params); !error.empty())
      throw io::ParamError(source + ": " + error);
    if (params.velocity_source == VelocitySource::Frames)
      throw io::ParamError(source +
                           ": parameter 'velocity_source' = 'frames' needs the "
                           "neighbouring frames, which the command line reads; pass guide_v / "
                           "guide_accel to cook_into (or v / accel on the guides) instead");
  }
  return params;
}

/// The Python signature of `Deformer(...)`: the rest inputs, then every parameter as a keyword
/// with its type and default (`typing.Literal` of the allowed values for a choice).
std::string deformer_init_signature() {
  std::string sig =
      "def __init__(self, groom: Curves, guides_rest: Curves, skin: Mesh | None = None, *";
  for (const ParamEntry& e : param_entries(Params())) {
    std::string type;
    std::string value;
    switch (e.kind) {
      case ParamKind::Bool:
        type = "bool";
        value = std::get<bool>(e.value) ? "True" : "False";
        break;
      case ParamKind::Int:
        type = "int";
        value = std::to_string(std::get<std::int64_t>(e.value));
        break;
      case ParamKind::Real:
        type = "float";
        value = nb::cast<std::string>(nb::repr(nb::float_(std::get<double>(e.value))));
        break;
      case ParamKind::Choice:
        type = "typing.Literal[";
        for (std::size_t i = 0; i < e.choices.size(); ++i)
          type += (i ? ", '" : "'") + std::string(e.choices[i]) + "'";
        type += "]";
        value = "'" + std::get<std::string>(e.value) + "'";
        break;
      case ParamKind::IntList:
        type = "list[int]";
        value = "[]";
        break;
    }
    sig += ", " + std::string(e.key) + ": " + type + " = " + value;
  }
  return sig + ") -> None";
}

/// The node set up once, its frame buffers, and copies of its rest inputs.
class Deformer {
 public:
  Deformer(const CurveSet& groom, const CurveSet& guides_rest, const Mesh* skin,
           const Params& params)
      : groom_(groom), guides_rest_(guides_rest) {
    if (skin != nullptr) skin_.emplace(*skin);
    setup_ = setup_node(groom_, guides_rest_, skin_ ? &*skin_ : nullptr, params);
  }

  /// Cooks one frame into the deformer's buffers.
  void cook(const CurveSet& guides_anim, std::span<const Vec3f> skin_anim) {
    check_skin(skin_anim);
    cook_frame(setup_, groom_, guides_rest_, guides_anim, skin_ ? &*skin_ : nullptr, skin_anim,
               workspace_, result_);
    // Kept for debug_geometry (guides are few; the caller's object may change or go).
    if (&guides_anim != &scratch_guides_) scratch_guides_ = guides_anim;
    cooked_ = true;
    points_in_workspace_ = true;
  }

  /// Cooks one frame straight into the caller's buffers (no output is built, nothing copied).
  void cook_into(const CurveSet& guides_anim, std::span<const Vec3f> skin_anim,
                 const FramePoints& to) {
    check_skin(skin_anim);
    cook_frame_points(setup_, groom_, guides_rest_, guides_anim, skin_ ? &*skin_ : nullptr,
                      skin_anim, workspace_, to, result_);
    cooked_ = true;
    points_in_workspace_ = false;
  }

  /// The guides of this deformer with positions (and `v` / `accel`) from caller arrays.
  CurveSet& guides_from(const float* positions, const float* v, const float* accel) {
    scratch_guides_ = guides_rest_;
    std::memcpy(scratch_guides_.positions_for_write().data(), positions,
                std::size_t(guides_rest_.points_num()) * sizeof(Vec3f));
    const auto set = [&](const char* name, const float* values) {
      AttributeSet& attrs = scratch_guides_.point_attributes();
      attrs.remove(name);
      if (values == nullptr) return;
      const std::size_t n = std::size_t(guides_rest_.points_num()) * 3;
      attrs.add(name, AttrType::Float32, 3).set_values(std::vector<float>(values, values + n));
    };
    set("v", v);
    set("accel", accel);
    return scratch_guides_;
  }

  const NodeSetup& setup() const { return setup_; }
  const CurveSet& groom() const { return groom_; }
  const CurveSet& guides_rest() const { return guides_rest_; }
  FrameResult& result() { return result_; }
  const FrameWorkspace& workspace() const { return workspace_; }
  /// The guides of the last cooked frame, or null before the first.
  const CurveSet* guides_anim() const { return cooked_ ? &scratch_guides_ : nullptr; }
  /// Whether the last frame's points are in the workspace (cook) or only the caller's (cook_into).
  bool points_in_workspace() const { return points_in_workspace_; }

 private:
  void check_skin(std::span<const Vec3f> skin_anim) const {
    if (skin_ && skin_anim.size() != std::size_t(skin_->points_num()))
      throw InputError("skin_anim: expected " + std::to_string(skin_->points_num()) +
                       " points (the rest skin's), got " + std::to_string(skin_anim.size()));
    if (!skin_ && !skin_anim.empty())
      throw std::invalid_argument("skin_anim given but the deformer has no skin");
  }

  CurveSet groom_;
  CurveSet guides_rest_;
  std::optional<Mesh> skin_;
  NodeSetup setup_;
  FrameWorkspace workspace_;
  FrameResult result_;
  CurveSet scratch_guides_;
  bool cooked_ = false;
  bool points_in_workspace_ = false;
};

/// A skin mesh from caller arrays, checked here (the Mesh constructor's preconditions) so that
/// a bad array is a ValueError naming the argument and the element.
Mesh make_mesh(const nb::ndarray<nb::ro>& positions, const nb::ndarray<nb::ro>& face_offsets,
               const nb::ndarray<nb::ro>& corner_points) {
  check_array<float>(positions, "positions", 3, -1);
  check_array<std::int32_t>(face_offsets, "face_offsets", 0, -1);
  check_array<std::int32_t>(corner_points, "corner_points", 0, -1);
  const std::size_t faces = face_offsets.shape(0);
  const auto* o = static_cast<const std::int32_t*>(face_offsets.data());
  if (faces == 0 || o[0] != 0)
    throw nb::value_error("face_offsets: must start with 0 (faces + 1 entries)");
  for (std::size_t f = 0; f + 1 < faces; ++f) {
    if (o[f + 1] - o[f] < 3)
      throw nb::value_error(
          ("face_offsets: face " + std::to_string(f) + " has fewer than 3 corners").c_str());
  }
  if (std::size_t(o[faces - 1]) != corner_points.shape(0))
    throw nb::value_error(("face_offsets: ends at " + std::to_string(o[faces - 1]) +
                           " but corner_points has " + std::to_string(corner_points.shape(0)) +
                           " entries")
                              .c_str());
  const std::size_t points = positions.shape(0);
  const auto* c = static_cast<const std::int32_t*>(corner_points.data());
  for (std::size_t i = 0; i < corner_points.shape(0); ++i) {
    if (c[i] < 0 || std::size_t(c[i]) >= points)
      throw nb::value_error(("corner_points: corner " + std::to_string(i) + " names point " +
                             std::to_string(c[i]) + ", not one of the " + std::to_string(points))
                                .c_str());
  }
  const auto* p = static_cast<const Vec3f*>(positions.data());
  return Mesh(std::vector<Vec3f>(p, p + points), std::vector<int>(o, o + faces),
              std::vector<int>(c, c + corner_points.shape(0)));
}

std::span<const Vec3f> skin_points(const std::optional<nb::ndarray<nb::ro>>& skin_anim) {
  if (!skin_anim) return {};
  check_array<float>(*skin_anim, "skin_anim", 3, -1);
  return {static_cast<const Vec3f*>(skin_anim->data()), skin_anim->shape(0)};
}

}  // namespace

NB_MODULE(_hairdeform, m) {
  m.doc() = "hairdeform: deform a dense hair groom from animated guide curves.";

  static nb::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  g_input_error = input_error.ptr();
  static nb::exception<io::ParamError> parameter_error(m, "ParameterError", PyExc_ValueError);
  g_parameter_error = parameter_error.ptr();
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const io::ParamError& e) {
      PyErr_SetString(g_parameter_error, e.what());
    } catch (const io::IoError& e) {
      PyErr_SetString(g_input_error, e.what());
    } catch (const InputError& e) {
      PyErr_SetString(g_input_error, e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  nb::class_<CurveSet>(m, "Curves",
                       "Open polyline curves with point, prim (per curve) and detail attributes.")
      .def(
          "__init__",
          [](CurveSet* self, nb::ndarray<nb::ro> offsets, nb::ndarray<nb::ro> positions,
             std::optional<nb::dict> point, std::optional<nb::dict> prim,
             std::optional<nb::dict> detail) {
            new (self) CurveSet(make_curves(offsets, positions, point, prim, detail));
          },
          "offsets"_a, "positions"_a, "point"_a = nb::none(), "prim"_a = nb::none(),
          "detail"_a = nb::none(),
          "Curves from `offsets` (int32, curves + 1, from 0) and `positions` (float32, (P, 3)), "
          "both C-contiguous; the values are copied into the new object. Attribute dicts map "
          "names to arrays of float32/float64/int32/int64 (one row per element) or lists of "
          "str.")
      .def_prop_ro("curves_num", &CurveSet::curves_num)
      .def_prop_ro("points_num", &CurveSet::points_num)
      .def_prop_ro(
          "offsets",
          [](nb::handle self) {
            return readonly_ints(nb::cast<const CurveSet&>(self).offsets(), self);
          },
          nb::for_getter(nb::sig("def offsets(self) -> numpy.typing.NDArray[numpy.int32]")),
          "Point offsets per curve (int32, curves + 1), a read-only view.")
      .def_prop_ro(
          "positions",
          [](nb::handle self) {
            CurveSet& c = nb::cast<CurveSet&>(self);
            return points_view(c.positions_for_write().data(), c.positions().size(), self);
          },
          "Point positions ((P, 3) float32), a writable view on this object's buffer.")
      .def_prop_ro(
          "point",
          [](nb::handle self) {
            return attributes_dict(nb::cast<const CurveSet&>(self).point_attributes(), self, true);
          },
          "Point attributes: name -> array view (strings and array attributes as lists).")
      .def_prop_ro(
          "prim",
          [](nb::handle self) {
            return attributes_dict(nb::cast<const CurveSet&>(self).curve_attributes(), self, false);
          },
          "Per-curve attributes: name -> array view.")
      .def_prop_ro(
          "detail",
          [](nb::handle self) {
            return attributes_dict(nb::cast<const CurveSet&>(self).detail_attributes(), self,
                                   false);
          },
          "Detail (whole-object) attributes: name -> array view.")
      .def(
          "copy", [](const CurveSet& c) { return CurveSet(c); },
          "An independent copy (cook's result is a view that the next cook overwrites).")
      .def("__repr__", [](const CurveSet& c) {
        return "<hairdeform.Curves " + std::to_string(c.curves_num()) + " curves, " +
               std::to_string(c.points_num()) + " points>";
      });

  nb::class_<Mesh>(m, "Mesh", "A polygon mesh (the skin).")
      .def(
          "__init__",
          [](Mesh* self, nb::ndarray<nb::ro> positions, nb::ndarray<nb::ro> face_offsets,
             nb::ndarray<nb::ro> corner_points) {
            new (self) Mesh(make_mesh(positions, face_offsets, corner_points));
          },
          "positions"_a, "face_offsets"_a, "corner_points"_a,
          "A mesh from `positions` (float32, (P, 3)), `face_offsets` (int32, faces + 1, from 0; "
          "at least 3 corners per face) and `corner_points` (int32, the point of each corner), "
          "all C-contiguous; the values are copied.")
      .def_prop_ro("points_num", &Mesh::points_num)
      .def_prop_ro("faces_num", &Mesh::faces_num)
      .def_prop_ro(
          "face_offsets",
          [](nb::handle self) {
            return readonly_ints(nb::cast<const Mesh&>(self).face_offsets(), self);
          },
          nb::for_getter(nb::sig("def face_offsets(self) -> numpy.typing.NDArray[numpy.int32]")),
          "Corner offsets per face (int32, faces + 1), a read-only view.")
      .def_prop_ro(
          "corner_points",
          [](nb::handle self) {
            return readonly_ints(nb::cast<const Mesh&>(self).corner_points(), self);
          },
          nb::for_getter(nb::sig("def corner_points(self) -> numpy.typing.NDArray[numpy.int32]")),
          "The point of each corner (int32), a read-only view.")
      .def_prop_ro(
          "positions",
          [](nb::handle self) {
            Mesh& mesh = nb::cast<Mesh&>(self);
            return points_view(mesh.positions_for_write().data(), std::size_t(mesh.points_num()),
                               self);
          },
          "Point positions ((P, 3) float32), a writable view.")
      .def("__repr__", [](const Mesh& mesh) {
        return "<hairdeform.Mesh " + std::to_string(mesh.points_num()) + " points, " +
               std::to_string(mesh.faces_num()) + " faces>";
      });

  m.def(
      "read",
      [](const std::string& path) {
        io::Warnings warnings;
        CurveSet c;
        {
          nb::gil_scoped_release release;
          c = io::read_curves(path, &warnings);
        }
        return c;
      },
      "path"_a, "Reads open curves from any format the command line reads.");
  m.def(
      "read_mesh",
      [](const std::string& path) {
        nb::gil_scoped_release release;
        return io::read_mesh(path);
      },
      "path"_a, "Reads a polygon mesh (a skin).");
  m.def(
      "write",
      [](const std::string& path, const CurveSet& curves, double time) {
        std::vector<std::string> warnings;
        {
          nb::gil_scoped_release release;
          io::write_geometry(path, io::from_curves(curves), &warnings, time);
        }
        return warnings;
      },
      "path"_a, "curves"_a, "time"_a = 0.0,
      "Writes `curves` atomically in the format named by the suffix, as the command line does "
      "(`time`: the .vtp TimeValue). Returns the writer's warnings.");
  m.def("_params_json", [] { return io::params_to_json(Params()); });
  m.def(
      "param_choices",
      [] {
        nb::dict out;
        for (const ParamEntry& e : param_entries(Params())) {
          if (e.choices.empty()) continue;
          nb::list names;
          for (const std::string_view c : e.choices) names.append(std::string(c));
          out[std::string(e.key).c_str()] = names;
        }
        return out;
      },
      "The allowed values of every choice parameter: key -> list of str, in SPEC order.");
  m.def("readable_suffixes", &io::readable_suffixes);
  m.def("writable_suffixes", &io::writable_suffixes);

  // help() and the stubs list every parameter with its type and default (they are read from
  // **params, one at a time, by params_from_kwargs).
  static const std::string deformer_signature = deformer_init_signature();
  nb::class_<Deformer>(m, "Deformer")
      .def(
          "__init__",
          [](Deformer* self, const CurveSet& groom, const CurveSet& guides_rest, const Mesh* skin,
             nb::kwargs kwargs) {
            const Params params = params_from_kwargs(kwargs);
            nb::gil_scoped_release release;
            new (self) Deformer(groom, guides_rest, skin, params);
          },
          "groom"_a, "guides_rest"_a, "skin"_a = nb::none(), "params"_a,
          nb::sig(deformer_signature.c_str()),
          "Sets the node up (capture, binding, skin binding) for `groom` and `guides_rest`, with "
          "the parameters of `hairdeform params` as keyword arguments. The rest inputs are "
          "copied.")
      .def_prop_ro(
          "warnings", [](const Deformer& d) { return d.setup().warnings; },
          "The set-up's warnings.")
      .def_prop_ro(
          "capture",
          [](nb::handle self) {
            const Capture& c = nb::cast<const Deformer&>(self).setup().capture;
            nb::dict out;
            out["offsets"] = IntArray(const_cast<int*>(c.offsets.data()), {c.offsets.size()}, self);
            out["guides"] =
                IntArray(const_cast<int*>(c.guide_ids.data()), {c.guide_ids.size()}, self);
            out["weights"] =
                FloatArray(const_cast<float*>(c.weights.data()), {c.weights.size()}, self);
            out["iteration"] =
                IntArray(const_cast<int*>(c.iteration.data()), {c.iteration.size()}, self);
            return out;
          },
          "Per curve c, its guides guides[offsets[c]:offsets[c+1]] and their weights (views); "
          "`iteration`: the capture pass that captured each curve.")
      .def_prop_ro(
          "capture_stats",
          [](const Deformer& d) {
            const CaptureStats& s = d.setup().capture_stats;
            nb::dict out;
            out["curves"] = s.curves;
            out["captured"] = s.captured;
            out["degenerate"] = s.degenerate;
            out["no_candidate"] = s.no_candidate;
            out["per_iteration"] = s.per_iteration;
            out["from_attributes"] = s.from_attributes;
            out["uncaptured_curves"] = d.setup().uncaptured_curves;
            return out;
          },
          "Capture statistics, and the groom curves no guide captured.")
      .def(
          "cook",
          [](nb::handle self, const CurveSet& guides_anim,
             std::optional<nb::ndarray<nb::ro>> skin_anim) {
            Deformer& d = nb::cast<Deformer&>(self);
            const std::span<const Vec3f> skin = skin_points(skin_anim);
            {
              nb::gil_scoped_release release;
              d.cook(guides_anim, skin);
            }
            return nb::cast(&d.result().deformed, nb::rv_policy::reference_internal, self);
          },
          "guides_anim"_a, "skin_anim"_a = nb::none(),
          nb::sig("def cook(self, guides_anim: Curves, skin_anim: "
                  "numpy.typing.NDArray[numpy.float32] | None = None) -> Curves"),
          "Cooks one frame. Returns output 1 (the deformed curves, with `v`/`accel` when the "
          "guides carry them) as a view on the deformer's frame buffer: valid until the next "
          "cook, which overwrites it; `.copy()` to keep it.")
      .def_prop_ro(
          "frame_warnings", [](Deformer& d) { return d.result().warnings; },
          "The last cook's warnings.")
      .def(
          "cook_into",
          [](Deformer& d, nb::ndarray<nb::ro> guide_positions, AnyWritableArray out,
             std::optional<AnyWritableArray> v, std::optional<AnyWritableArray> accel,
             std::optional<nb::ndarray<nb::ro>> guide_v,
             std::optional<nb::ndarray<nb::ro>> guide_accel,
             std::optional<nb::ndarray<nb::ro>> skin_anim) {
            const int guide_points = d.guides_rest().points_num();
            const std::int64_t groom_points = d.groom().points_num();
            check_array<float>(guide_positions, "guide_positions", 3, guide_points);
            if (guide_v) check_array<float>(*guide_v, "guide_v", 3, guide_points);
            if (guide_accel) check_array<float>(*guide_accel, "guide_accel", 3, guide_points);
            check_array<float>(out, "out", 3, groom_points);
            if (v) check_array<float>(*v, "v", 3, groom_points);
            if (accel) check_array<float>(*accel, "accel", 3, groom_points);
            const std::span<const Vec3f> skin = skin_points(skin_anim);
            nb::gil_scoped_release release;
            CurveSet& guides = d.guides_from(
                static_cast<const float*>(guide_positions.data()),
                guide_v ? static_cast<const float*>(guide_v->data()) : nullptr,
                guide_accel ? static_cast<const float*>(guide_accel->data()) : nullptr);
            const auto span_of = [&](std::optional<AnyWritableArray>& a) {
              return a ? std::span<Vec3f>(static_cast<Vec3f*>(a->data()), std::size_t(groom_points))
                       : std::span<Vec3f>();
            };
            d.cook_into(
                guides, skin,
                {std::span<Vec3f>(static_cast<Vec3f*>(out.data()), std::size_t(groom_points)),
                 span_of(v), span_of(accel)});
            // A frame without motion writes no v / accel: the caller's arrays get zeros.
            const VelocityMode motion = d.result().velocity;
            if (v && motion == VelocityMode::None)
              std::memset(v->data(), 0, std::size_t(groom_points) * sizeof(Vec3f));
            if (accel && motion != VelocityMode::Centred)
              std::memset(accel->data(), 0, std::size_t(groom_points) * sizeof(Vec3f));
          },
          "guide_positions"_a, "out"_a, "v"_a = nb::none(), "accel"_a = nb::none(),
          "guide_v"_a = nb::none(), "guide_accel"_a = nb::none(), "skin_anim"_a = nb::none(),
          "The DCC path: cooks from the animated guide points ((G, 3) float32, the rest guides' "
          "point order); the deformer writes the groom's points, in groom order (uncaptured "
          "curves at rest), straight into `out` ((P, 3) float32) and, when given, `v` and "
          "`accel` (zero when the frame has none), with no copy and no output built. "
          "`guide_v` / `guide_accel` are the guides' point velocity and acceleration.");

  m.def(
      "debug_geometry",
      [](Deformer& d, std::vector<int> curves, const std::string& mode) {
        if (d.guides_anim() == nullptr)
          throw std::invalid_argument("debug_geometry: cook a frame first");
        if (!d.points_in_workspace())
          throw std::invalid_argument(
              "debug_geometry: the last frame was cooked into the caller's arrays (cook_into); "
              "cook() it to see its debug geometry");
        DebugMode debug;
        if (mode == "guides")
          debug = DebugMode::GuideSelection;
        else if (mode == "extrapolated")
          debug = DebugMode::ExtrapolatedGuides;
        else
          throw std::invalid_argument(
              "debug_geometry: mode must be 'guides' or 'extrapolated', "
              "got '" +
              mode + "'");
        for (const int c : curves)
          if (c < 0 || c >= d.groom().curves_num())
            throw std::invalid_argument("debug_geometry: curve " + std::to_string(c) +
                                        " is not in the groom (" +
                                        std::to_string(d.groom().curves_num()) + " curves)");
        return build_debug_geometry(d.setup(), debug, curves, d.groom(), d.guides_rest(),
                                    *d.guides_anim(), d.workspace().state,
                                    deformed_groom_points(d.setup(), d.workspace(), d.result()));
      },
      "deformer"_a, "curves"_a, "mode"_a = "guides",
      "The debug geometry of the last cooked frame for groom curve numbers `curves`: 'guides' "
      "(each curve with its guides at rest and deformed) or 'extrapolated' (the blended "
      "guide).");
}

}  // namespace hair::python
