#include "hair/node.h"

#include "hair/check.h"
#include "parallel.h"

#include <algorithm>
#include <chrono>
#include <unordered_map>

namespace hair {
namespace {

std::vector<std::int64_t> read_curve_ids(const CurveSet& groom) {
  std::vector<std::int64_t> ids(groom.curves_num());
  const Attribute* id = groom.curve_attributes().find("id");
  if (id == nullptr) {
    for (int c = 0; c < groom.curves_num(); ++c) ids[c] = c;
    return ids;
  }
  if (id->is_array() || id->tuple_size() != 1 ||
      !(id->type() == AttrType::Int32 || id->type() == AttrType::Int64)) {
    throw InputError("prim attribute 'id' must be one integer per curve");
  }
  for (int c = 0; c < groom.curves_num(); ++c) {
    ids[c] = id->type() == AttrType::Int32 ? id->values<std::int32_t>()[c]
                                           : id->values<std::int64_t>()[c];
  }
  return ids;
}

void add_prim_string(CurveSet& curves, const char* name, const std::vector<std::string>& values) {
  curves.curve_attributes().add(name, AttrType::String, 1).set_values(values);
}

}  // namespace

NodeSetup setup_node(const CurveSet& groom_rest, const CurveSet& guides_rest, const Mesh* skin_rest,
                     const Params& params) {
  HAIR_CHECK_MSG(validate(params).empty(), validate(params));
  NodeSetup s;
  s.params = params;
  s.warnings = param_warnings(params);
  if (params.uncaptured == UncapturedMode::Skin && skin_rest == nullptr) {
    throw InputError("uncaptured = skin needs a skin (--skin-rest and --skin-anim)");
  }
  s.curve_ids = read_curve_ids(groom_rest);

  s.capture = capture_guides(groom_rest, guides_rest, params, &s.capture_stats);
  s.warnings.insert(s.warnings.end(), s.capture_stats.warnings.begin(),
                    s.capture_stats.warnings.end());
  s.guides = prepare_guides_rest(guides_rest, s.capture, params);
  s.binding = bind_groom(groom_rest, s.capture, s.guides, params);

  bool computed_skin = false;
  if (skin_rest != nullptr) {
    s.skin = read_skin_binding(groom_rest, *skin_rest);
    if (s.skin.prim.empty()) {
      s.skin = bind_roots(groom_rest, *skin_rest);
      computed_skin = true;
    }
  }

  for (int c = 0; c < groom_rest.curves_num(); ++c) {
    const bool captured = s.capture.is_captured(c);
    if (!captured) s.uncaptured_curves.push_back(c);
    if (captured || params.uncaptured == UncapturedMode::Skin) s.output_curves.push_back(c);
    if (!captured && params.uncaptured == UncapturedMode::Skin) s.skin_curves.push_back(c);
  }

  // Output attributes: the groom's, plus id, capture and skin binding; no stale motion.
  CurveSet annotated = groom_rest;
  if (!annotated.curve_attributes().contains("id")) {
    Attribute& id = annotated.curve_attributes().add("id", AttrType::Int32, 1);
    std::span<std::int32_t> v = id.values_for_write<std::int32_t>();
    for (int c = 0; c < annotated.curves_num(); ++c) v[c] = c;
  }
  write_capture_attributes(s.capture, annotated);
  if (computed_skin) write_skin_binding(s.skin, annotated);
  for (AttrDomain d : {AttrDomain::Point, AttrDomain::Primitive, AttrDomain::Detail}) {
    annotated.attributes(d).remove("v");
    annotated.attributes(d).remove("accel");
  }
  s.deformed_template = annotated.subset(s.output_curves);
  if (params.uncaptured != UncapturedMode::Delete)
    s.uncaptured_output = annotated.subset(s.uncaptured_curves);

  if (params.debug != DebugMode::None) {
    std::unordered_map<std::int64_t, int> by_id;
    for (int c = 0; c < groom_rest.curves_num(); ++c) by_id.emplace(s.curve_ids[c], c);
    std::vector<std::int64_t> unknown;
    for (const std::int64_t id : params.debug_ids) {
      const auto it = by_id.find(id);
      if (it == by_id.end()) {
        unknown.push_back(id);
      } else {
        s.debug_curves.push_back(it->second);
      }
    }
    if (!unknown.empty()) {
      std::string list;
      for (const std::int64_t id : unknown) list += (list.empty() ? "" : ", ") + std::to_string(id);
      throw InputError("debug_ids name curves the groom does not have: " + list);
    }
    if (params.debug_ids.empty()) s.warnings.push_back("debug is set but debug_ids is empty");
  }
  return s;
}

void cook_frame_points(const NodeSetup& s, const CurveSet& groom_rest, const CurveSet& guides_rest,
                       const CurveSet& guides_anim, const Mesh* skin_rest,
                       std::span<const Vec3f> skin_anim, FrameWorkspace& ws, const FramePoints& to,
                       FrameResult& r, std::span<const Vec3f> skin_velocity) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t points = static_cast<std::size_t>(groom_rest.points_num());
  HAIR_CHECK_EQ(to.positions.size(), points);
  HAIR_CHECK(to.velocity.empty() || to.velocity.size() == points);
  HAIR_CHECK(to.acceleration.empty() || to.acceleration.size() == points);
  r.warnings.clear();
  check_guides_anim(guides_rest, guides_anim);
  const bool has_skin = skin_rest != nullptr && !s.skin.prim.empty();
  if (has_skin && static_cast<int>(skin_anim.size()) != skin_rest->points_num()) {
    throw InputError("the animated skin has " + std::to_string(skin_anim.size()) +
                     " points, the rest skin " + std::to_string(skin_rest->points_num()));
  }
  prepare_guides_anim(s.guides, guides_anim, s.params, ws.state, &r.warnings);
  const auto motion_start = std::chrono::steady_clock::now();
  const bool no_velocity = ws.skip_velocity || s.params.velocity_source == VelocitySource::None;
  if (no_velocity) {
    ws.motion.mode = VelocityMode::None;
  } else {
    compute_guide_motion(s.guides, guides_anim, ws.state, s.params, ws.motion_workspace, ws.motion,
                         &r.warnings);
  }
  r.velocity = ws.motion.mode;
  if (!ws.sequence_velocity) {
    ws.sequence_velocity = r.velocity;
    if (r.velocity == VelocityMode::None && !no_velocity) {
      r.warnings.push_back("the animated guides have no 'v': no velocity is written");
    }
  } else if (*ws.sequence_velocity != r.velocity) {
    throw InputError(std::string("velocity reconstruction changes to '") +
                     velocity_mode_name(r.velocity) + "' (the first frame used '" +
                     velocity_mode_name(*ws.sequence_velocity) +
                     "'): give every frame the same attributes");
  }
  r.stats.velocity_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - motion_start).count();
  const bool moving = r.velocity != VelocityMode::None;
  const bool accelerating = r.velocity == VelocityMode::Centred;
  std::span<Vec3f> velocity = to.velocity;
  std::span<Vec3f> acceleration = to.acceleration;
  if (moving && velocity.empty()) {
    ws.velocity.resize(points);
    velocity = ws.velocity;
  }
  if (accelerating && acceleration.empty()) {
    ws.acceleration.resize(points);
    acceleration = ws.acceleration;
  }
  std::span<const Vec3f> targets;
  if (has_skin) {
    ws.root_targets.resize(groom_rest.curves_num());
    skin_attachment_points(*skin_rest, skin_anim, s.skin, ws.root_targets);
    targets = ws.root_targets;
  }
  DeformStats stats;
  deform_groom({groom_rest, s.capture, s.binding, s.guides, ws.state, s.params, targets,
                moving ? &ws.motion : nullptr},
               {to.positions, moving ? velocity : std::span<Vec3f>(),
                accelerating ? acceleration : std::span<Vec3f>(), &stats});
  if (!s.skin_curves.empty()) {
    const bool skin_moving =
        moving && static_cast<int>(skin_velocity.size()) == skin_rest->points_num();
    skin_deform_curves(groom_rest, *skin_rest, skin_rest->positions(), skin_anim, s.skin,
                       s.skin_curves, to.positions,
                       skin_moving ? skin_velocity : std::span<const Vec3f>(),
                       skin_moving ? velocity : std::span<Vec3f>());
    if (moving && !skin_moving) {
      r.warnings.push_back("curves moved with the skin get v = 0 (the animated skin has no 'v')");
    }
  }
  r.stats.max_segment_error = stats.max_segment_error;
  r.stats.max_tightening_move = stats.max_tightening_move;
  r.stats.deform_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() -
      r.stats.velocity_s;
}

namespace {

/// Whether output 1 holds every groom curve (in groom order: output_curves is ascending).
bool output_is_whole_groom(const NodeSetup& s) {
  return s.output_curves.size() == s.curve_ids.size();
}

/// The point attribute `name` of `curves` as 3-vectors to write (a float32 3-tuple "vector"
/// attribute, added when missing).
std::span<Vec3f> vectors_for_write(CurveSet& curves, const char* name) {
  Attribute* a = curves.point_attributes().find_for_write(name);
  if (a == nullptr) {
    a = &curves.point_attributes().add(name, AttrType::Float32, 3);
    a->set_qualifier("vector");
  }
  const std::span<float> values = a->values_for_write<float>();
  return {reinterpret_cast<Vec3f*>(values.data()), values.size() / 3};
}

}  // namespace

void cook_frame(const NodeSetup& s, const CurveSet& groom_rest, const CurveSet& guides_rest,
                const CurveSet& guides_anim, const Mesh* skin_rest,
                std::span<const Vec3f> skin_anim, FrameWorkspace& ws, FrameResult& r,
                std::span<const Vec3f> skin_velocity) {
  const auto start = std::chrono::steady_clock::now();
  if (r.deformed.curves_num() != s.deformed_template.curves_num() ||
      r.deformed.points_num() != s.deformed_template.points_num()) {
    r.deformed = s.deformed_template;
  }
  // Output 1 is the template with the deformed points of its curves. When it holds every curve
  // of the groom (nothing deleted; the curves keep their order), the frame is deformed straight
  // into it: no copy, and no second set of per-point buffers. `v` and `accel` are given to the
  // deformer when the run's velocity (known after the first frame) may write them.
  const bool whole_groom = output_is_whole_groom(s);
  if (whole_groom) {
    const bool may_move = !ws.skip_velocity && s.params.velocity_source != VelocitySource::None &&
                          ws.sequence_velocity != VelocityMode::None;
    const bool may_accelerate =
        may_move && (!ws.sequence_velocity || *ws.sequence_velocity == VelocityMode::Centred);
    const std::span<Vec3f> v = may_move ? vectors_for_write(r.deformed, "v") : std::span<Vec3f>();
    const std::span<Vec3f> accel =
        may_accelerate ? vectors_for_write(r.deformed, "accel") : std::span<Vec3f>();
    cook_frame_points(s, groom_rest, guides_rest, guides_anim, skin_rest, skin_anim, ws,
                      {r.deformed.positions_for_write(), v, accel}, r, skin_velocity);
  } else {
    ws.positions.resize(groom_rest.points_num());
    cook_frame_points(s, groom_rest, guides_rest, guides_anim, skin_rest, skin_anim, ws,
                      {ws.positions, {}, {}}, r, skin_velocity);
  }
  const bool moving = r.velocity != VelocityMode::None;
  const bool accelerating = r.velocity == VelocityMode::Centred;
  if (!whole_groom) {
    // The output's curves gathered from the groom's points, curve by curve in parallel.
    const std::span<Vec3f> out = r.deformed.positions_for_write();
    const std::span<Vec3f> v = moving ? vectors_for_write(r.deformed, "v") : std::span<Vec3f>();
    const std::span<Vec3f> accel =
        accelerating ? vectors_for_write(r.deformed, "accel") : std::span<Vec3f>();
    parallel_for(static_cast<int>(s.output_curves.size()), 1024, [&](int begin, int end) {
      for (int k = begin; k < end; ++k) {
        const IndexRange from = groom_rest.points(s.output_curves[k]);
        const int to = r.deformed.points(k).start;
        std::copy_n(ws.positions.data() + from.start, from.size, out.data() + to);
        if (!v.empty()) std::copy_n(ws.velocity.data() + from.start, from.size, v.data() + to);
        if (!accel.empty()) {
          std::copy_n(ws.acceleration.data() + from.start, from.size, accel.data() + to);
        }
      }
    });
  }
  if (!moving) r.deformed.point_attributes().remove("v");
  if (!accelerating) r.deformed.point_attributes().remove("accel");
  // Output 2 at rest, with v = 0 when this frame writes velocity (SPEC §6, §7).
  const bool uncaptured_moving = r.uncaptured.point_attributes().contains("v");
  if (r.uncaptured.curves_num() != s.uncaptured_output.curves_num() ||
      r.uncaptured.points_num() != s.uncaptured_output.points_num() ||
      uncaptured_moving != moving) {
    r.uncaptured = s.uncaptured_output;
    if (moving) {
      Attribute& v = r.uncaptured.point_attributes().add("v", AttrType::Float32, 3);
      v.set_qualifier("vector");
    }
  }
  if (s.params.debug != DebugMode::None) {
    r.debug = build_debug_geometry(s, groom_rest, guides_rest, guides_anim, ws.state,
                                   deformed_groom_points(s, ws, r));
  }
  r.stats.deform_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() -
      r.stats.velocity_s;
}

std::span<const Vec3f> deformed_groom_points(const NodeSetup& s, const FrameWorkspace& ws,
                                             const FrameResult& r) {
  if (output_is_whole_groom(s)) return r.deformed.positions();
  return {ws.positions.data(), ws.positions.size()};
}

CurveSet build_debug_geometry(const NodeSetup& s, const CurveSet& groom_rest,
                              const CurveSet& guides_rest, const CurveSet& guides_anim,
                              const GuideState& anim, std::span<const Vec3f> deformed) {
  return build_debug_geometry(s, s.params.debug, s.debug_curves, groom_rest, guides_rest,
                              guides_anim, anim, deformed);
}

CurveSet build_debug_geometry(const NodeSetup& s, DebugMode mode, std::span<const int> curves,
                              const CurveSet& groom_rest, const CurveSet& guides_rest,
                              const CurveSet& guides_anim, const GuideState& anim,
                              std::span<const Vec3f> deformed) {
  struct Piece {
    std::vector<Vec3f> points;
    std::vector<std::uint8_t> extended;
    std::string role;
    std::int64_t curve_id;
    int guide;
    float weight;
    Vec3f color;
  };
  std::vector<Piece> pieces;
  const auto copy_points = [](std::span<const Vec3f> all, IndexRange pts) {
    return std::vector<Vec3f>(all.begin() + pts.start, all.begin() + pts.one_after_last());
  };
  for (const int c : curves) {
    const std::int64_t id = s.curve_ids[c];
    const IndexRange pts = groom_rest.points(c);
    if (mode == DebugMode::GuideSelection) {
      pieces.push_back({copy_points(deformed, pts), {}, "curve", id, -1, 1.0f, Vec3f(1, 1, 1)});
      const auto ids = s.capture.guides_of(c);
      const auto weights = s.capture.weights_of(c);
      for (std::size_t i = 0; i < ids.size(); ++i) {
        pieces.push_back({copy_points(guides_rest.positions(), guides_rest.points(ids[i])),
                          {},
                          "guide_rest",
                          id,
                          ids[i],
                          weights[i],
                          Vec3f(0, 0, 0.5f)});
        pieces.push_back({copy_points(guides_anim.positions(), guides_anim.points(ids[i])),
                          {},
                          "guide_anim",
                          id,
                          ids[i],
                          weights[i],
                          Vec3f(0.5f, 0, 0)});
      }
    } else {
      if (!s.capture.is_captured(c)) continue;
      const BlendedGuide b = blended_guide(s.capture, s.binding, s.guides, anim, groom_rest, c);
      pieces.push_back({b.rest, b.extended, "blended_rest", id, -1, 1.0f, Vec3f(0, 0, 0.5f)});
      pieces.push_back({b.anim, b.extended, "blended_anim", id, -1, 1.0f, Vec3f(0.5f, 0, 0)});
    }
  }
  std::vector<int> counts;
  for (const Piece& p : pieces) counts.push_back(static_cast<int>(p.points.size()));
  CurveSet out(counts);
  std::vector<std::string> roles;
  std::vector<std::int32_t> curve_ids, guide_ids, extended;
  std::vector<float> weights, colors;
  auto positions = out.positions_for_write();
  int at = 0;
  for (const Piece& p : pieces) {
    std::copy(p.points.begin(), p.points.end(), positions.begin() + at);
    at += static_cast<int>(p.points.size());
    roles.push_back(p.role);
    curve_ids.push_back(static_cast<std::int32_t>(p.curve_id));
    guide_ids.push_back(p.guide);
    weights.push_back(p.weight);
    colors.insert(colors.end(), {p.color.x(), p.color.y(), p.color.z()});
    for (std::size_t j = 0; j < p.points.size(); ++j)
      extended.push_back(p.extended.empty() ? 0 : p.extended[j]);
  }
  add_prim_string(out, "debug_role", roles);
  out.curve_attributes().add("debug_curve", AttrType::Int32, 1).set_values(curve_ids);
  out.curve_attributes().add("guide", AttrType::Int32, 1).set_values(guide_ids);
  out.curve_attributes().add("weight", AttrType::Float32, 1).set_values(weights);
  Attribute& cd = out.curve_attributes().add("Cd", AttrType::Float32, 3);
  cd.set_qualifier("color");
  cd.set_values(colors);
  if (mode == DebugMode::ExtrapolatedGuides) {
    out.point_attributes().add("extrapolated", AttrType::Int32, 1).set_values(extended);
  }
  return out;
}

}  // namespace hair
