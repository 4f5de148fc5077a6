#include "hair/velocity.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "hair/check.h"
#include "parallel.h"

namespace hair {
namespace {

/// Principal rotation vector of a unit quaternion (angle in [0, pi] times the axis).
Vec3d log_rotation(Eigen::Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

/// A 3-value point attribute as floats; false when `name` is absent or of another shape.
bool read_vectors(const CurveSet& curves, const char* name, std::vector<Vec3f>& r_values) {
  const Attribute* a = curves.point_attributes().find(name);
  if (a == nullptr || a->is_array() || !a->is_numeric() || a->tuple_size() != 3) return false;
  r_values.resize(curves.points_num());
  copy_as_floats(*a, std::span<float>(r_values.data()->data(), 3 * r_values.size()));
  return true;
}

}  // namespace

const char* velocity_mode_name(VelocityMode mode) {
  switch (mode) {
    case VelocityMode::None:
      return "none";
    case VelocityMode::Backward:
      return "backward";
    case VelocityMode::Centred:
      return "centred";
  }
  return "none";
}

void compute_guide_motion(const GuideRest& rest, const CurveSet& guides_anim,
                          const GuideState& anim, const Params& params, MotionWorkspace& ws,
                          GuideMotion& m, std::vector<std::string>* r_warnings) {
  if (!read_vectors(guides_anim, "v", m.velocity)) {
    m.mode = VelocityMode::None;
    return;
  }
  const bool centred = read_vectors(guides_anim, "accel", m.acceleration);
  m.mode = centred ? VelocityMode::Centred : VelocityMode::Backward;
  const int points = guides_anim.points_num();
  if (!centred) m.acceleration.assign(points, Vec3f::Zero());
  const double h = 1.0 / params.fps;
  const auto p = guides_anim.positions();

  // Neighbouring frames by the same code as the positions (orient and twist as now); only
  // their rotations are read.
  std::vector<Quatf>& orient = ws.orient;
  orient.clear();
  if (!rest.orient.empty()) {
    // The rotation comes from the orient attribute: it has no neighbouring values, so the
    // frames at t +- h use the current orient (angular velocity from twist_rate only).
    orient.resize(anim.rotations.size());
    for (std::size_t i = 0; i < orient.size(); ++i) orient[i] = anim.rotations[i] * rest.orient[i];
  }
  // The reconstructed positions (double, as the positions' own path reads them), guide by guide.
  ws.positions.resize(points);
  ws.positions_plus.resize(centred ? points : 0);
  parallel_for(points, 4096, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const Vec3d x = p[i].cast<double>();
      const Vec3d step = h * m.velocity[i].cast<double>();
      if (centred) {
        const Vec3d bend = 0.5 * h * h * m.acceleration[i].cast<double>();
        ws.positions[i] = x - step + bend;
        ws.positions_plus[i] = x + step + bend;
      } else {
        ws.positions[i] = x - step;
      }
    }
  });
  prepare_guide_frames(rest, ws.positions, orient, anim.twist, params, ws.minus);
  if (centred) prepare_guide_frames(rest, ws.positions_plus, orient, anim.twist, params, ws.plus);

  std::vector<float>& twist_rate = ws.twist_rate;
  twist_rate.clear();
  if (const Attribute* a = guides_anim.point_attributes().find("twist_rate");
      a != nullptr && a->is_numeric() && !a->is_array() && a->tuple_size() == 1) {
    twist_rate.resize(points);
    copy_as_floats(*a, twist_rate);
  }
  m.angular_velocity.assign(points, Vec3f::Zero());
  m.angular_acceleration.assign(points, Vec3f::Zero());
  m.packed.resize(points);
  m.tip_linear.resize(rest.guides_num());
  std::vector<std::uint8_t>& aliased = ws.aliased;
  aliased.assign(rest.guides_num(), 0);
  const double hd = 1.0 / params.fps;
  parallel_for(rest.guides_num(), 16, [&](int begin, int end) {
    for (int g = begin; g < end; ++g) {
      const IndexRange pts = rest.points(g);
      if (!rest.degenerate[g]) {
        for (const int i : pts) {
          const Eigen::Quaterniond& q = anim.rotations_precise[i];
          const Eigen::Quaterniond& qm = ws.minus.rotations_precise[i];
          const Vec3d back = log_rotation(q * qm.conjugate());
          Vec3d w;
          double largest;
          if (centred) {
            const Eigen::Quaterniond& qp = ws.plus.rotations_precise[i];
            const Vec3d across = log_rotation(qp * qm.conjugate());
            const Vec3d ahead = log_rotation(qp * q.conjugate());
            w = across / (2.0 * hd);
            m.angular_acceleration[i] = ((ahead - back) / (hd * hd)).cast<float>();
            largest = across.norm();
          } else {
            w = back / hd;
            largest = back.norm();
          }
          if (!twist_rate.empty()) w += double(twist_rate[i]) * anim.tangents[i].cast<double>();
          m.angular_velocity[i] = w.cast<float>();
          if (largest > std::numbers::pi - 0.1) aliased[g] = 1;
        }
      }
      // The guide's points packed for the blend, and its tip's motion as a linear function of
      // the offset past the tip.
      for (const int i : pts) {
        m.packed[i] = pack_motion(m.velocity[i], m.acceleration[i], m.angular_velocity[i],
                                  m.angular_acceleration[i]);
      }
      if (pts.size == 0) continue;
      const int t = pts.last();
      const Vec3f& w = m.angular_velocity[t];
      const Vec3f& alpha = m.angular_acceleration[t];
      std::array<Eigen::Vector4f, 12>& r = m.tip_linear[g];
      const auto constant = pack_motion(m.velocity[t], m.acceleration[t], w, alpha);
      std::copy(constant.begin(), constant.end(), r.begin());
      for (int axis = 0; axis < 3; ++axis) {
        const Vec3f e = Vec3f::Unit(axis);
        const auto linear = pack_motion(w.cross(e), alpha.cross(e) + w.cross(w.cross(e)),
                                        Vec3f::Zero(), Vec3f::Zero());
        std::copy(linear.begin(), linear.end(), r.begin() + 3 * (axis + 1));
      }
    }
  });
  if (r_warnings != nullptr) {
    std::string list;
    int count = 0;
    for (int g = 0; g < rest.guides_num(); ++g) {
      if (!aliased[g]) continue;
      if (count < 10) list += (count ? ", " : "") + std::to_string(g);
      ++count;
    }
    if (count > 0) {
      r_warnings->push_back(
          "guides turn by more than pi - 0.1 between neighbouring frames (angular "
          "velocity aliases): " +
          list + (count > 10 ? " and " + std::to_string(count - 10) + " more" : ""));
    }
  }
}

void motion_from_positions(std::span<const Vec3f> p0, std::span<const Vec3f> p1,
                           std::span<const Vec3f> p2, int at, double h, std::span<Vec3f> r_v,
                           std::span<Vec3f> r_accel) {
  const std::size_t n = p0.size();
  HAIR_CHECK(p1.size() == n && r_v.size() == n && r_accel.size() == n);
  HAIR_CHECK(p2.empty() ? (at == 0 || at == 1) : (p2.size() == n && at >= 0 && at <= 2));
  HAIR_CHECK(h > 0.0);
  // Velocity weights of p0, p1, p2 for each position (the parabola's slope there, times 2h).
  static constexpr double kSlope[3][3] = {{-3.0, 4.0, -1.0}, {-1.0, 0.0, 1.0}, {1.0, -4.0, 3.0}};
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d a = p0[i].cast<double>();
    const Vec3d b = p1[i].cast<double>();
    if (p2.empty()) {
      r_v[i] = ((b - a) / h).cast<float>();
      r_accel[i] = Vec3f::Zero();
      continue;
    }
    const Vec3d c = p2[i].cast<double>();
    const double* w = kSlope[at];
    r_v[i] = ((w[0] * a + w[1] * b + w[2] * c) / (2.0 * h)).cast<float>();
    r_accel[i] = ((a - 2.0 * b + c) / (h * h)).cast<float>();
  }
}

}  // namespace hair
