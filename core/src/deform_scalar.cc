#include "deform_scalar.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "binding_layout.h"
#include "parallel.h"
#include "per_thread.h"

namespace hair::scalar {
namespace {

using reference::BlendedGuide;
using reference::GuideReading;
using reference::PointMotion;
using reference::Vec3;

PointMotion motion_at(const GuideMotion& m, int k) {
  return {m.velocity[k].cast<double>(), m.acceleration[k].cast<double>(),
          m.angular_velocity[k].cast<double>(), m.angular_acceleration[k].cast<double>()};
}

/// Guide `g`'s twist (this state minus rest) at `u` in [0, 1].
double twist_at(const GuideRest& rest, const GuideState& state, int g, double u) {
  return sample_guide(rest, state, g, static_cast<float>(std::min(u, 1.0))).twist;
}

/// Per-thread buffers of deform_groom_scalar, grown to the longest curve and then reused.
struct CurveBuffers {
  std::vector<Vec3> rest;
  std::vector<double> arc;
  std::vector<BlendedGuide> blended;
  std::vector<Vec3> positions;
  std::vector<Vec3> before;
  std::vector<Vec3> velocity;
  std::vector<Vec3> acceleration;

  void reserve(int n) {
    if (static_cast<int>(rest.size()) >= n) return;
    rest.resize(n);
    arc.resize(n);
    blended.resize(n);
    positions.resize(n);
    before.resize(n);
    velocity.resize(n);
    acceleration.resize(n);
  }
};

/// Per-thread buffers of blend_point, one entry per guide of the curve.
struct PointBuffers {
  std::vector<double> weights;
  std::vector<GuideReading> readings;
  std::vector<double> twists;
};

}  // namespace

GuideReading read_guide(const GuideRest& rest, const GuideState& state, const GuideMotion* motion,
                        int g, double u) {
  const GuideSample sample = sample_guide(rest, state, g, static_cast<float>(u));
  GuideReading out;
  out.position = sample.position.cast<double>();
  out.tangent = sample.tangent.cast<double>();
  out.rotation = sample.rotation.cast<double>();
  out.past_tip = sample.extended;
  if (motion == nullptr) return out;
  const IndexRange pts = rest.points(g);
  if (u >= 1.0 || pts.size < 2) {
    const int tip = pts.last();
    out.motion = reference::carry_rigidly(motion_at(*motion, tip),
                                          out.position - state.positions[tip].cast<double>());
    return out;
  }
  const PointMotion a = motion_at(*motion, sample.segment);
  const PointMotion b = motion_at(*motion, sample.segment + 1);
  const double f = sample.fraction;
  out.motion = {a.v + f * (b.v - a.v), a.a + f * (b.a - a.a), a.w + f * (b.w - a.w),
                a.alpha + f * (b.alpha - a.alpha)};
  return out;
}

BlendedGuide blend_point(const CurveSet& groom_rest, const Capture& capture, const Binding& binding,
                         const GuideRest& guides, const GuideState& anim, const GuideMotion* motion,
                         const Params& params, int c, int j, bool* r_past_tip) {
  PointBuffers& buffers = detail::per_thread<PointBuffers>();
  const auto ids = capture.guides_of(c);
  const auto weights = capture.weights_of(c);
  const std::size_t k = ids.size();
  buffers.weights.assign(weights.begin(), weights.end());
  buffers.readings.resize(k);
  buffers.twists.assign(k, 0.0);
  const double s = binding.arc_lengths(c)[j];
  const double curve_length = binding.curve_length(c);
  const bool has_twist = !anim.twist.empty();
  bool past_tip = false;
  for (std::size_t i = 0; i < k; ++i) {
    const int g = ids[i];
    const double guide_length = guides.length[g];
    buffers.readings[i] = read_guide(guides, anim, motion, g, s / guide_length);
    past_tip = past_tip || buffers.readings[i].past_tip;
    if (has_twist) {
      buffers.twists[i] =
          reference::guide_twist([&](double u) { return twist_at(guides, anim, g, u); },
                                 guide_length, curve_length, s, params.twist_extension);
    }
  }
  const std::size_t lead =
      std::max_element(buffers.weights.begin(), buffers.weights.end()) - buffers.weights.begin();
  BlendedGuide b = reference::blend_readings(
      buffers.weights, buffers.readings,
      has_twist ? std::span<const double>(buffers.twists) : std::span<const double>(), lead);
  b.rest = groom_rest.positions()[groom_rest.points(c).start + j].cast<double>() -
           binding.offsets(c)[j].cast<double>();
  b.twist += reference::parameter_twist(params, s, binding.blended_length(c), curve_length);
  if (r_past_tip != nullptr) *r_past_tip = past_tip;
  return b;
}

void deform_groom_scalar(const DeformInputs& in, const DeformOutputs& to) {
  const CurveSet& groom = in.groom_rest;
  const GuideMotion* motion =
      in.motion != nullptr && in.motion->mode != VelocityMode::None ? in.motion : nullptr;
  const bool want_accel =
      motion != nullptr && motion->mode == VelocityMode::Centred && !to.acceleration.empty();
  const int curves_num = groom.curves_num();
  const auto rest_positions = groom.positions();
  // Per chunk maxima of the statistics, reduced afterwards (max is order-independent).
  constexpr int kGrain = 64;
  const int chunks = (curves_num + kGrain - 1) / kGrain;
  // (The calling thread's buffers, reused: no allocation after the first frame.)
  std::vector<double>& chunk_segment_error =
      detail::per_thread<std::vector<double>, struct ChunkSegmentError>();
  std::vector<double>& chunk_tightening =
      detail::per_thread<std::vector<double>, struct ChunkTightening>();
  chunk_segment_error.assign(std::max(chunks, 1), 0.0);
  chunk_tightening.assign(std::max(chunks, 1), 0.0);
  parallel_for(chunks, 1, [&](int chunk_begin, int chunk_end) {
    CurveBuffers& buf = detail::per_thread<CurveBuffers>();
    for (int chunk = chunk_begin; chunk < chunk_end; ++chunk) {
      for (int visit = chunk * kGrain; visit < std::min(curves_num, (chunk + 1) * kGrain);
           ++visit) {
        // In the binding's visit order: curves side by side on the scalp, reading the same
        // guides while they are in cache.
        const int c = in.binding.layout().visits[visit].curve;
        const IndexRange pts = groom.points(c);
        const int n = pts.size;
        Vec3f* positions = to.positions.data() + pts.start;
        if (!in.capture.is_captured(c)) {
          std::copy_n(rest_positions.data() + pts.start, n, positions);
          if (motion != nullptr) std::fill_n(to.velocity.data() + pts.start, n, Vec3f::Zero());
          if (want_accel) std::fill_n(to.acceleration.data() + pts.start, n, Vec3f::Zero());
          continue;
        }
        buf.reserve(n);
        for (int j = 0; j < n; ++j) {
          buf.rest[j] = rest_positions[pts.start + j].cast<double>();
          buf.arc[j] = in.binding.arc_lengths(c)[j];
          buf.blended[j] = blend_point(groom, in.capture, in.binding, in.guides, in.anim, motion,
                                       in.params, c, j);
        }
        reference::CurveOutput out{.positions = std::span(buf.positions).first(n),
                                   .before = std::span(buf.before).first(n)};
        if (motion != nullptr) out.velocity = std::span(buf.velocity).first(n);
        if (want_accel) out.acceleration = std::span(buf.acceleration).first(n);
        const Vec3 target =
            in.root_targets.empty() ? Vec3::Zero() : Vec3(in.root_targets[c].cast<double>());
        const double moved = reference::deform_curve(
            in.params, std::span(buf.rest).first(n), std::span(buf.arc).first(n),
            std::span(buf.blended).first(n), in.root_targets.empty() ? nullptr : &target, out);
        for (int j = 0; j < n; ++j) {
          positions[j] = buf.positions[j].cast<float>();
          if (motion != nullptr) to.velocity[pts.start + j] = buf.velocity[j].cast<float>();
          if (want_accel) to.acceleration[pts.start + j] = buf.acceleration[j].cast<float>();
        }
        if (to.stats == nullptr) continue;
        chunk_tightening[chunk] = std::max(chunk_tightening[chunk], moved);
        const float* arc = in.binding.arc_lengths(c).data();
        for (int j = 1; j < n; ++j) {
          const float l = arc[j] - arc[j - 1];
          if (l > 0.0f) {
            chunk_segment_error[chunk] =
                std::max(chunk_segment_error[chunk],
                         double(std::abs((positions[j] - positions[j - 1]).norm() - l) / l));
          }
        }
      }
    }
  });
  if (to.stats != nullptr) {
    to.stats->max_segment_error =
        *std::max_element(chunk_segment_error.begin(), chunk_segment_error.end());
    to.stats->max_tightening_move =
        *std::max_element(chunk_tightening.begin(), chunk_tightening.end());
  }
}

}  // namespace hair::scalar
