#include "hair/params.h"

#include "hair/text.h"

#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <sstream>

namespace hair {
namespace {

template <class E>
struct ChoiceName {
  E value;
  std::string_view name;
};

constexpr std::array<ChoiceName<RadiusMode>, 2> kRadiusModes{
    {{RadiusMode::Computed, "computed"}, {RadiusMode::Explicit, "explicit"}}};
constexpr std::array<ChoiceName<DeformMode>, 3> kDeformModes{
    {{DeformMode::SwingSlide, "swing_slide"},
     {DeformMode::SwingPinned, "swing_pinned"},
     {DeformMode::Translate, "translate"}}};
constexpr std::array<ChoiceName<Extrapolation>, 2> kExtrapolations{
    {{Extrapolation::Polynomial, "polynomial"}, {Extrapolation::Linear, "linear"}}};
constexpr std::array<ChoiceName<TwistExtension>, 3> kTwistExtensions{
    {{TwistExtension::Extrapolate, "extrapolate"},
     {TwistExtension::Hold, "hold"},
     {TwistExtension::Normalize, "normalize"}}};
constexpr std::array<ChoiceName<UncapturedMode>, 3> kUncapturedModes{
    {{UncapturedMode::Separate, "separate"},
     {UncapturedMode::Delete, "delete"},
     {UncapturedMode::Skin, "skin"}}};
constexpr std::array<ChoiceName<DebugMode>, 3> kDebugModes{
    {{DebugMode::None, "none"},
     {DebugMode::GuideSelection, "guide_selection"},
     {DebugMode::ExtrapolatedGuides, "extrapolated_guides"}}};
constexpr std::array<ChoiceName<WeightKernel>, 3> kWeightKernels{
    {{WeightKernel::Shepard, "shepard"},
     {WeightKernel::Gaussian, "gaussian"},
     {WeightKernel::Uniform, "uniform"}}};

constexpr std::array<ChoiceName<VelocitySource>, 3> kVelocitySources{
    {{VelocitySource::Attribute, "attribute"},
     {VelocitySource::Frames, "frames"},
     {VelocitySource::None, "none"}}};

/// How one key is read and written.
struct Accessor {
  std::string_view key;
  ParamKind kind;
  std::function<ParamValue(const Params&)> get;
  /// Returns an error message or "".
  std::function<std::string(Params&, const ParamValue&)> set;
  std::vector<std::string_view> choices;
};

std::string type_error(std::string_view key, std::string_view expected) {
  std::ostringstream out;
  out << "parameter '" << key << "' expects " << expected;
  return out.str();
}

template <class T>
Accessor real_key(std::string_view key, T Params::*member) {
  return {key,
          ParamKind::Real,
          [member](const Params& p) { return ParamValue(double(p.*member)); },
          [key, member](Params& p, const ParamValue& v) -> std::string {
            if (const double* d = std::get_if<double>(&v)) {
              p.*member = static_cast<T>(*d);
            } else if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) {
              p.*member = static_cast<T>(*i);
            } else {
              return type_error(key, "a number");
            }
            return "";
          },
          {}};
}

Accessor int_key(std::string_view key, int Params::*member) {
  return {key,
          ParamKind::Int,
          [member](const Params& p) { return ParamValue(std::int64_t{p.*member}); },
          [key, member](Params& p, const ParamValue& v) -> std::string {
            const std::int64_t* i = std::get_if<std::int64_t>(&v);
            if (i == nullptr) return type_error(key, "an integer");
            if (*i < -(std::int64_t{1} << 31) || *i >= (std::int64_t{1} << 31)) {
              return type_error(key, "an integer that fits in 32 bits");
            }
            p.*member = static_cast<int>(*i);
            return "";
          },
          {}};
}

Accessor bool_key(std::string_view key, bool Params::*member) {
  return {key,
          ParamKind::Bool,
          [member](const Params& p) { return ParamValue(p.*member); },
          [key, member](Params& p, const ParamValue& v) -> std::string {
            const bool* b = std::get_if<bool>(&v);
            if (b == nullptr) return type_error(key, "true or false");
            p.*member = *b;
            return "";
          },
          {}};
}

template <class E, std::size_t N>
Accessor choice_key(std::string_view key, E Params::*member,
                    const std::array<ChoiceName<E>, N>& names) {
  std::vector<std::string_view> choices;
  for (const auto& n : names) choices.push_back(n.name);
  return {key, ParamKind::Choice,
          [member, &names](const Params& p) {
            for (const auto& n : names) {
              if (n.value == p.*member) return ParamValue(std::string(n.name));
            }
            return ParamValue(std::string("?"));
          },
          [key, member, &names](Params& p, const ParamValue& v) -> std::string {
            std::string allowed;
            for (const auto& n : names)
              allowed += (allowed.empty() ? "" : ", ") + std::string(n.name);
            const std::string* s = std::get_if<std::string>(&v);
            if (s == nullptr) return type_error(key, "one of " + allowed);
            for (const auto& n : names) {
              if (n.name == *s) {
                p.*member = n.value;
                return "";
              }
            }
            return "parameter '" + std::string(key) + "': unknown value " + quote(*s) +
                   " (expected one of " + allowed + ")";
          },
          choices};
}

const std::vector<Accessor>& accessors() {
  static const std::vector<Accessor> table = [] {
    std::vector<Accessor> t;
    t.push_back(choice_key("radius_mode", &Params::radius_mode, kRadiusModes));
    t.push_back(real_key("radius", &Params::radius));
    t.push_back(real_key("radius_scale", &Params::radius_scale));
    t.push_back(real_key("radius_scale_relaxed", &Params::radius_scale_relaxed));
    t.push_back(int_key("spacing_neighbors", &Params::spacing_neighbors));
    t.push_back(real_key("max_angle", &Params::max_angle));
    t.push_back(real_key("max_angle_relaxed", &Params::max_angle_relaxed));
    t.push_back(real_key("min_length_ratio", &Params::min_length_ratio));
    t.push_back(real_key("min_length_ratio_relaxed", &Params::min_length_ratio_relaxed));
    t.push_back(bool_key("use_max_length_ratio", &Params::use_max_length_ratio));
    t.push_back(real_key("max_length_ratio", &Params::max_length_ratio));
    t.push_back(real_key("max_length_ratio_relaxed", &Params::max_length_ratio_relaxed));
    t.push_back(int_key("max_guides", &Params::max_guides));
    t.push_back(int_key("iterations", &Params::iterations));
    t.push_back(choice_key("mode", &Params::mode, kDeformModes));
    t.push_back(bool_key("preserve_length", &Params::preserve_length));
    t.push_back(choice_key("extrapolation", &Params::extrapolation, kExtrapolations));
    t.push_back(bool_key("use_twist", &Params::use_twist));
    t.push_back(real_key("twist", &Params::twist));
    t.push_back(choice_key("twist_extension", &Params::twist_extension, kTwistExtensions));
    t.push_back(real_key("tightening", &Params::tightening));
    t.push_back(real_key("fps", &Params::fps));
    t.push_back(choice_key("uncaptured", &Params::uncaptured, kUncapturedModes));
    t.push_back(choice_key("debug", &Params::debug, kDebugModes));
    t.push_back({"debug_ids",
                 ParamKind::IntList,
                 [](const Params& p) { return ParamValue(p.debug_ids); },
                 [](Params& p, const ParamValue& v) -> std::string {
                   if (const auto* list = std::get_if<std::vector<std::int64_t>>(&v)) {
                     p.debug_ids = *list;
                   } else if (const auto* one = std::get_if<std::int64_t>(&v)) {
                     p.debug_ids = {*one};
                   } else {
                     return type_error("debug_ids", "a list of integers");
                   }
                   return "";
                 },
                 {}});
    t.push_back(int_key("frame_neighbors", &Params::frame_neighbors));
    t.push_back(choice_key("weight_kernel", &Params::weight_kernel, kWeightKernels));
    t.push_back(choice_key("velocity_source", &Params::velocity_source, kVelocitySources));
    return t;
  }();
  return table;
}

std::string range_error(std::string_view key, double value, std::string_view range) {
  std::ostringstream out;
  out << "parameter '" << key << "' = " << value << " is out of range (allowed: " << range << ")";
  return out.str();
}

}  // namespace

std::vector<ParamEntry> param_entries(const Params& params) {
  std::vector<ParamEntry> entries;
  for (const Accessor& a : accessors()) {
    entries.push_back({a.key, a.kind, a.get(params), a.choices});
  }
  return entries;
}

std::string set_param(Params& params, std::string_view key, const ParamValue& value) {
  for (const Accessor& a : accessors()) {
    if (a.key == key) return a.set(params, value);
  }
  return "unknown parameter " + quote(key) + " (hairdeform params lists them all)";
}

std::string validate(const Params& p) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const auto angle = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= std::numbers::pi; };
  struct RealRule {
    std::string_view key;
    double value;
    bool (*ok)(double);
    std::string_view range;
  };
  const RealRule reals[] = {
      {"radius", p.radius, +positive, "> 0"},
      {"radius_scale", p.radius_scale, +positive, "> 0"},
      {"radius_scale_relaxed", p.radius_scale_relaxed, +positive, "> 0"},
      {"max_angle", p.max_angle, +angle, "[0, pi]"},
      {"max_angle_relaxed", p.max_angle_relaxed, +angle, "[0, pi]"},
      {"min_length_ratio", p.min_length_ratio, +non_negative, ">= 0"},
      {"min_length_ratio_relaxed", p.min_length_ratio_relaxed, +non_negative, ">= 0"},
      {"max_length_ratio", p.max_length_ratio, +positive, "> 0"},
      {"max_length_ratio_relaxed", p.max_length_ratio_relaxed, +positive, "> 0"},
      {"twist", p.twist, [](double v) { return std::isfinite(v); }, "finite"},
      {"tightening", p.tightening, [](double v) { return v >= 0.0 && v <= 1.0; }, "[0, 1]"},
      {"fps", p.fps, +positive, "> 0"},
  };
  for (const RealRule& r : reals) {
    if (!r.ok(r.value)) return range_error(r.key, r.value, r.range);
  }
  struct IntRule {
    std::string_view key;
    int value;
    int min;
  };
  const IntRule ints[] = {{"spacing_neighbors", p.spacing_neighbors, 1},
                          {"max_guides", p.max_guides, 1},
                          {"iterations", p.iterations, 1},
                          {"frame_neighbors", p.frame_neighbors, 3}};
  for (const IntRule& r : ints) {
    if (r.value < r.min) return range_error(r.key, r.value, ">= " + std::to_string(r.min));
  }
  return "";
}

std::vector<std::string> param_warnings(const Params& p) {
  std::vector<std::string> warnings;
  const auto stricter = [&](std::string_view key, bool is_stricter) {
    if (is_stricter) {
      warnings.push_back("parameter '" + std::string(key) + "_relaxed' is stricter than '" +
                         std::string(key) + "'");
    }
  };
  stricter("radius_scale", p.radius_scale_relaxed < p.radius_scale);
  stricter("max_angle", p.max_angle_relaxed < p.max_angle);
  stricter("min_length_ratio", p.min_length_ratio_relaxed > p.min_length_ratio);
  stricter("max_length_ratio", p.max_length_ratio_relaxed < p.max_length_ratio);
  return warnings;
}

}  // namespace hair
