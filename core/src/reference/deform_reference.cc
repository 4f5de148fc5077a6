#include "deform_reference.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace hair::reference {
namespace {

std::vector<Vec3> points_of(const CurveSet& curves, int c) {
  std::vector<Vec3> p;
  for (const int i : curves.points(c)) p.push_back(curves.positions()[i].cast<double>());
  return p;
}

std::vector<double> arc_lengths(std::span<const Vec3> p) {
  std::vector<double> arc(p.size(), 0.0);
  for (std::size_t j = 1; j < p.size(); ++j) arc[j] = arc[j - 1] + (p[j] - p[j - 1]).norm();
  return arc;
}

/// A point attribute of `curves` as doubles, `k` per point; empty when absent.
std::vector<double> point_values(const CurveSet& curves, const char* name, int k) {
  const Attribute* a = curves.point_attributes().find(name);
  if (a == nullptr || a->is_array() || !a->is_numeric() || a->tuple_size() != k) return {};
  std::vector<float> values(static_cast<std::size_t>(curves.points_num()) * k);
  copy_as_floats(*a, values);
  return std::vector<double>(values.begin(), values.end());
}

/// The principal rotation vector of a unit quaternion.
Vec3 log_rotation(Quat q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Vec3 axis = q.vec();
  const double s = axis.norm();
  if (s < 1e-300) return Vec3::Zero();
  return axis / s * (2.0 * std::atan2(s, q.w()));
}

/// Arc length of x(σ) = bσ + cσ² from 0 to σ (composite 5-point Gauss-Legendre: exact to
/// rounding for the smooth speeds of a parabola).
double parabola_arc(const Vec3& b, const Vec3& c, double sigma) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  constexpr int kPieces = 64;
  double sum = 0.0;
  for (int piece = 0; piece < kPieces; ++piece) {
    const double a0 = sigma * piece / kPieces;
    const double a1 = sigma * (piece + 1) / kPieces;
    const double mid = 0.5 * (a0 + a1);
    const double half = 0.5 * (a1 - a0);
    for (int i = 0; i < 5; ++i) sum += half * w[i] * (b + 2.0 * c * (mid + half * x[i])).norm();
  }
  return sum;
}

/// σ at which the parabola's arc length from the tip is `e` (bisection then Newton).
double parabola_sigma(const Vec3& b, const Vec3& c, double e) {
  double lo = 0.0;
  double hi = std::max(e / std::max(b.norm(), 1e-12), 1e-12);
  while (parabola_arc(b, c, hi) < e) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * (1.0 + hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (parabola_arc(b, c, mid) < e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Normalised lerp between neighbouring rotations (SPEC §3 allows slerp or nlerp; the fast
/// paths use nlerp, so the oracle does too and is compared with them to rounding).
Quat nlerp_aligned(const Quat& a, Quat b, double f) {
  if (a.coeffs().dot(b.coeffs()) < 0) b.coeffs() = -b.coeffs();
  Quat q;
  q.coeffs() = (a.coeffs() + f * (b.coeffs() - a.coeffs())).normalized();
  return q;
}

PointMotion lerp(const PointMotion& a, const PointMotion& b, double f) {
  return {a.v + f * (b.v - a.v), a.a + f * (b.a - a.a), a.w + f * (b.w - a.w),
          a.alpha + f * (b.alpha - a.alpha)};
}

/// Segment k (u_k <= u < u_{k+1}, clamped to the guide) and the fraction f along it.
std::pair<int, double> segment_at(std::span<const double> rest_u, double u) {
  const int n = static_cast<int>(rest_u.size());
  int k = static_cast<int>(std::upper_bound(rest_u.begin(), rest_u.end(), u) - rest_u.begin()) - 1;
  k = std::clamp(k, 0, n - 2);
  const double span = rest_u[k + 1] - rest_u[k];
  const double f = span > 0 ? std::clamp((u - rest_u[k]) / span, 0.0, 1.0) : 0.0;
  return {k, f};
}

/// The rest state of one guide (SPEC §4 at rest: the identity rotations).
GuideFrames rest_state(std::vector<Vec3> p, Extrapolation extrapolation) {
  GuideFrames g;
  g.points = std::move(p);
  g.arc = arc_lengths(g.points);
  g.length = g.arc.back();
  g.tangents = point_tangents(g.points, g.length);
  g.frames =
      rotation_minimising_frames(g.points, g.tangents, rest_root_frame(g.tangents[0]), g.length);
  g.rotations.assign(g.points.size(), Quat::Identity());
  g.twist.assign(g.points.size(), 0.0);
  g.extension = fit_extension(g.points, g.arc, g.length, extrapolation);
  return g;
}

/// The state of every guide at one time from its points (SPEC §4), `orient` (x, y, z, w per
/// point, or empty) and `twist` (per point, or empty; minus the rest twist).
std::vector<GuideFrames> guide_states(const CurveSet& guides, std::span<const Vec3> positions,
                                      std::span<const std::uint8_t> degenerate,
                                      const std::vector<GuideFrames>& rest,
                                      const std::vector<std::vector<int>>& neighbours,
                                      std::span<const double> orient_rest,
                                      std::span<const double> orient,
                                      std::span<const double> twist_rest,
                                      std::span<const double> twist, const Params& params) {
  const int guides_num = guides.curves_num();
  std::vector<GuideFrames> states(guides_num);
  // Per guide its own points and tangents first: the neighbourhoods read the neighbours' roots
  // and root tangents.
  for (int g = 0; g < guides_num; ++g) {
    GuideFrames& s = states[g];
    for (const int i : guides.points(g)) s.points.push_back(positions[i]);
    s.arc = arc_lengths(s.points);
    s.length = s.arc.empty() || s.arc.back() <= 0 ? rest[g].length : s.arc.back();
    if (degenerate[g]) continue;
    s.tangents = point_tangents(s.points, s.length);
  }
  for (int g = 0; g < guides_num; ++g) {
    GuideFrames& s = states[g];
    const IndexRange pts = guides.points(g);
    s.twist.assign(pts.size, 0.0);
    if (!twist.empty()) {
      for (int j = 0; j < pts.size; ++j) {
        s.twist[j] = twist[pts.start + j] - (twist_rest.empty() ? 0.0 : twist_rest[pts.start + j]);
      }
    }
    if (degenerate[g]) {
      s.tangents.assign(pts.size, Vec3::UnitX());
      s.frames.assign(pts.size, Mat3::Identity());
      s.rotations.assign(pts.size, Quat::Identity());
      continue;
    }
    s.rotations.resize(pts.size);
    if (!orient.empty() && !orient_rest.empty()) {
      for (int j = 0; j < pts.size; ++j) {
        const double* a = &orient[4 * (pts.start + j)];
        const double* r = &orient_rest[4 * (pts.start + j)];
        const Quat qa = Quat(a[3], a[0], a[1], a[2]).normalized();
        const Quat qr = Quat(r[3], r[0], r[1], r[2]).normalized();
        s.rotations[j] = (qa * qr.conjugate()).normalized();
      }
    } else {
      std::vector<Vec3> roots_rest, roots_anim, tangents_rest, tangents_anim;
      double spacing_sum = 0.0;
      int others = 0;
      for (const int o : neighbours[g]) {
        roots_rest.push_back(rest[o].points[0]);
        roots_anim.push_back(states[o].points[0]);
        tangents_rest.push_back(rest[o].tangents[0]);
        tangents_anim.push_back(states[o].tangents[0]);
        if (o != g) {
          spacing_sum += (rest[o].points[0] - rest[g].points[0]).norm();
          ++others;
        }
      }
      // l: the mean distance to the other neighbours' roots (the guide's length without any).
      const double spacing = others > 0 && spacing_sum > 0 ? spacing_sum / others : rest[g].length;
      const Mat3 m =
          neighbourhood_rotation(roots_rest, roots_anim, tangents_rest, tangents_anim, spacing)
              .value_or(Mat3::Identity());
      const Mat3 root = anim_root_frame(m, rest[g].frames[0], s.tangents[0]);
      s.frames = rotation_minimising_frames(s.points, s.tangents, root, s.length);
      for (int j = 0; j < pts.size; ++j) {
        s.rotations[j] = Quat(Mat3(s.frames[j] * rest[g].frames[j].transpose())).normalized();
      }
    }
    s.extension = fit_extension(s.points, s.arc, s.length, params.extrapolation);
  }
  return states;
}

}  // namespace

// ---- SPEC §4 ----

std::vector<Vec3> point_tangents(std::span<const Vec3> p, double length) {
  const int n = static_cast<int>(p.size());
  const double tiny = 1e-9 * length;
  std::vector<Vec3> t(n, Vec3::UnitX());
  for (int j = 0; j < n; ++j) {
    if (j > 0 && (p[j] - p[j - 1]).norm() <= tiny) {
      t[j] = t[j - 1];
      continue;
    }
    const Vec3 d = p[std::min(j + 1, n - 1)] - p[std::max(j - 1, 0)];
    t[j] = d.norm() > tiny ? Vec3(d.normalized()) : (j > 0 ? t[j - 1] : Vec3::UnitX());
  }
  return t;
}

Mat3 rest_root_frame(const Vec3& t) {
  const Vec3 a = t.cwiseAbs();
  int axis = 0;
  if (a.y() < a[axis]) axis = 1;
  if (a.z() < a[axis]) axis = 2;
  const Vec3 n = t.cross(Vec3::Unit(axis)).normalized();
  Mat3 f;
  f << t, n, t.cross(n);
  return f;
}

std::vector<Mat3> rotation_minimising_frames(std::span<const Vec3> p, std::span<const Vec3> t,
                                             const Mat3& root, double length) {
  std::vector<Mat3> frames(p.size(), root);
  const double tiny = 1e-9 * length;
  for (std::size_t j = 1; j < p.size(); ++j) {
    const Mat3& f = frames[j - 1];
    const Vec3 v1 = p[j] - p[j - 1];
    if (v1.norm() <= tiny) {
      frames[j] = f;
      continue;
    }
    // Reflect the frame in the plane bisecting the segment, then in the plane that takes the
    // reflected tangent onto t[j] (Wang, Jüttler, Zheng and Liu 2008).
    const double c1 = v1.squaredNorm();
    const Vec3 n_l = f.col(1) - (2.0 / c1) * v1.dot(f.col(1)) * v1;
    const Vec3 t_l = f.col(0) - (2.0 / c1) * v1.dot(f.col(0)) * v1;
    const Vec3 v2 = t[j] - t_l;
    const double c2 = v2.squaredNorm();
    Vec3 n = c2 > 0 ? Vec3(n_l - (2.0 / c2) * v2.dot(n_l) * v2) : n_l;
    n = (n - n.dot(t[j]) * t[j]).normalized();
    frames[j] << t[j], n, t[j].cross(n);
  }
  return frames;
}

std::vector<std::vector<int>> frame_neighbours(const CurveSet& guides_rest,
                                               std::span<const std::uint8_t> degenerate,
                                               int count) {
  const int guides_num = guides_rest.curves_num();
  std::vector<std::vector<int>> out(guides_num);
  for (int g = 0; g < guides_num; ++g) {
    if (degenerate[g]) continue;
    const Vec3 root = guides_rest.positions()[guides_rest.offsets()[g]].cast<double>();
    std::vector<std::pair<double, int>> by_distance;
    for (int o = 0; o < guides_num; ++o) {
      if (degenerate[o]) continue;
      const Vec3 other = guides_rest.positions()[guides_rest.offsets()[o]].cast<double>();
      by_distance.emplace_back((other - root).norm(), o);
    }
    std::sort(by_distance.begin(), by_distance.end());
    for (std::size_t k = 0; k < by_distance.size() && static_cast<int>(k) < count; ++k) {
      out[g].push_back(by_distance[k].second);
    }
  }
  return out;
}

std::optional<Mat3> neighbourhood_rotation(std::span<const Vec3> roots_rest,
                                           std::span<const Vec3> roots_anim,
                                           std::span<const Vec3> tangents_rest,
                                           std::span<const Vec3> tangents_anim, double spacing) {
  const std::size_t n = roots_rest.size();
  Vec3 c = Vec3::Zero(), c_anim = Vec3::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    c += roots_rest[k] / double(n);
    c_anim += roots_anim[k] / double(n);
  }
  const double lambda = 0.01 * spacing * spacing;
  Mat3 s = Mat3::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    s += (roots_anim[k] - c_anim) * (roots_rest[k] - c).transpose();
    s += lambda * tangents_anim[k] * tangents_rest[k].transpose();
  }
  const Eigen::JacobiSVD<Mat3> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sigma = svd.singularValues();
  if (!(sigma(0) > 0) || sigma(1) < 1e-6 * sigma(0)) return std::nullopt;
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return Mat3(svd.matrixU() * d * svd.matrixV().transpose());
}

Mat3 anim_root_frame(const Mat3& m, const Mat3& rest_root, const Vec3& anim_tangent) {
  const Mat3 f = m * rest_root;
  const double cosine = std::clamp(f.col(0).dot(anim_tangent), -1.0, 1.0);
  const Mat3 turn = cosine < -1.0 + 1e-12 ? Mat3(Eigen::AngleAxisd(std::numbers::pi, f.col(1)))
                                          : Mat3(Quat::FromTwoVectors(f.col(0), anim_tangent));
  return turn * f;
}

// ---- SPEC §3 ----

Extension fit_extension(std::span<const Vec3> p, std::span<const double> arc, double length,
                        Extrapolation mode) {
  const int n = static_cast<int>(p.size());
  Extension x;
  x.tip = p[n - 1];
  for (int j = n - 2; j >= 0; --j) {
    if ((x.tip - p[j]).norm() > 1e-9 * length) {
      x.b = (x.tip - p[j]).normalized();
      break;
    }
  }
  if (mode != Extrapolation::Polynomial || n < 3) return x;
  // Least squares in b, c of x(σ_j) - tip = b σ_j + c σ_j² over the last min(4, n) points
  // but the tip (which the parabola passes through by construction).
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 2, 3> r = Eigen::Matrix<double, 2, 3>::Zero();
  for (int j = n - std::min(4, n); j < n - 1; ++j) {
    const double sg = arc[j] - length;
    const Eigen::Vector2d basis(sg, sg * sg);
    a += basis * basis.transpose();
    r += basis * (p[j] - x.tip).transpose();
  }
  if (std::abs(a.determinant()) <= 1e-12 * a(0, 0) * a(1, 1) || !(a(0, 0) > 0)) return x;
  const Eigen::Matrix<double, 2, 3> bc = a.inverse() * r;
  if (bc.row(0).norm() < 1e-9) return x;
  x.b = bc.row(0).transpose();
  x.c = bc.row(1).transpose();
  return x;
}

Vec3 extension_point(const Extension& x, double e) {
  if (x.c.isZero()) return x.tip + x.b * e;
  const double sigma = parabola_sigma(x.b, x.c, e);
  return x.tip + x.b * sigma + x.c * (sigma * sigma);
}

Vec3 extension_tangent(const Extension& x, double e) {
  if (x.c.isZero()) return x.b.norm() > 0 ? Vec3(x.b.normalized()) : Vec3::UnitX();
  const Vec3 d = x.b + 2.0 * x.c * parabola_sigma(x.b, x.c, e);
  return d.norm() > 0 ? Vec3(d.normalized()) : Vec3::UnitX();
}

GuideReading read_guide(std::span<const double> rest_u, const GuideFrames& state,
                        std::span<const PointMotion> motion, double u) {
  const int n = static_cast<int>(state.points.size());
  GuideReading out;
  if (u >= 1.0 || n < 2) {
    const int tip = n - 1;
    out.past_tip = u > 1.0 && n >= 2;
    out.position = out.past_tip ? extension_point(state.extension, (u - 1.0) * state.length)
                                : state.points[tip];
    out.tangent = out.past_tip ? extension_tangent(state.extension, (u - 1.0) * state.length)
                               : state.tangents[tip];
    out.rotation = state.rotations[tip];
    if (!motion.empty()) out.motion = carry_rigidly(motion[tip], out.position - state.points[tip]);
    return out;
  }
  const auto [k, f] = segment_at(rest_u, u);
  out.position = state.points[k] + f * (state.points[k + 1] - state.points[k]);
  out.tangent = (state.tangents[k] + f * (state.tangents[k + 1] - state.tangents[k])).normalized();
  out.rotation = nlerp_aligned(state.rotations[k], state.rotations[k + 1], f);
  if (!motion.empty()) out.motion = lerp(motion[k], motion[k + 1], f);
  return out;
}

PointMotion carry_rigidly(const PointMotion& tip, const Vec3& d) {
  return {tip.v + tip.w.cross(d), tip.a + tip.alpha.cross(d) + tip.w.cross(tip.w.cross(d)), tip.w,
          tip.alpha};
}

BlendedGuide blend_readings(std::span<const double> weights, std::span<const GuideReading> now,
                            std::span<const double> twists, std::size_t lead) {
  BlendedGuide b;
  Eigen::Vector4d rotation = Eigen::Vector4d::Zero();
  Vec3 tangent = Vec3::Zero();
  const Eigen::Vector4d reference = now[lead].rotation.coeffs();
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double w = weights[i];
    b.anim += w * now[i].position;
    Eigen::Vector4d q = now[i].rotation.coeffs();
    if (q.dot(reference) < 0) q = -q;
    rotation += w * q;
    tangent += w * now[i].tangent;
    if (!twists.empty()) b.twist += w * twists[i];
    b.motion.v += w * now[i].motion.v;
    b.motion.a += w * now[i].motion.a;
    b.motion.w += w * now[i].motion.w;
    b.motion.alpha += w * now[i].motion.alpha;
  }
  b.rotation.coeffs() = rotation.normalized();
  b.tangent = tangent.norm() > 0 ? Vec3(tangent.normalized()) : Vec3::UnitX();
  return b;
}

// ---- SPEC §5 ----

double parameter_twist(const Params& params, double s, double blended_length, double curve_length) {
  if (!params.use_twist) return 0.0;
  switch (params.twist_extension) {
    case TwistExtension::Extrapolate:
      return params.twist * s / blended_length;
    case TwistExtension::Hold:
      return params.twist * std::min(s, blended_length) / blended_length;
    case TwistExtension::Normalize:
      return params.twist * s / std::max(curve_length, blended_length);
  }
  return 0.0;
}

Vec3 rotate_about(const Vec3& v, const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis) * v;
}

Vec3 displace(DeformMode mode, const Vec3& p, const BlendedGuide& b) {
  if (mode == DeformMode::Translate) return p + b.anim - b.rest;
  Vec3 v = b.rotation * (p - b.rest);
  if (b.twist != 0.0 && b.tangent.norm() > 0) v = rotate_about(v, b.tangent.normalized(), b.twist);
  return b.anim + v;
}

void attach_root(std::span<Vec3> points, const Vec3& target) {
  const Vec3 move = target - points[0];
  for (Vec3& p : points) p += move;
}

Vec3 preserve_step(const Vec3& placed_previous, const Vec3& before_previous, const Vec3& before,
                   double l, const Vec3& blended_tangent, double* r_stretch) {
  Vec3 d = before - placed_previous;
  if (!(d.norm() > 0)) d = before - before_previous;
  if (!(d.norm() > 0)) d = blended_tangent;
  const double length = d.norm();
  if (r_stretch != nullptr) *r_stretch = length > 0 ? l / length : 0.0;
  return length > 0 ? Vec3(placed_previous + l * (d / length)) : placed_previous;
}

void preserve_length(std::span<const Vec3> before, std::span<const double> arc,
                     std::span<const BlendedGuide> blended, std::span<Vec3> r_points,
                     std::span<double> r_condition) {
  if (before.empty()) return;
  r_points[0] = before[0];
  if (!r_condition.empty()) r_condition[0] = 1.0;
  for (std::size_t j = 1; j < before.size(); ++j) {
    double a = 0.0;
    r_points[j] = preserve_step(r_points[j - 1], before[j - 1], before[j], arc[j] - arc[j - 1],
                                blended[j].tangent, &a);
    if (!r_condition.empty())
      r_condition[j] = std::max(1.0, std::abs(1.0 - a)) * r_condition[j - 1] + a;
  }
}

double tighten(std::span<Vec3> points, std::span<const BlendedGuide> blended,
               std::span<const Vec3> rest_points, double amount) {
  double largest = 0.0;
  for (std::size_t j = 0; j < points.size(); ++j) {
    const double d_rest = (rest_points[j] - blended[j].rest).norm();
    const Vec3 arm = points[j] - blended[j].anim;
    const double d_anim = arm.norm();
    if (!(d_anim > d_rest)) continue;
    const double scale = 1.0 + amount * (d_rest / d_anim - 1.0);
    const Vec3 moved = blended[j].anim + arm * scale;
    largest = std::max(largest, (moved - points[j]).norm());
    points[j] = moved;
  }
  return largest;
}

// ---- SPEC §6 ----

void transport_motion(DeformMode mode, const BlendedGuide& b, const Vec3& p, Vec3* r_velocity,
                      Vec3* r_acceleration) {
  const PointMotion& m = b.motion;
  const bool swing = mode != DeformMode::Translate;
  const Vec3 r = p - b.anim;
  if (r_velocity != nullptr) *r_velocity = swing ? Vec3(m.v + m.w.cross(r)) : m.v;
  if (r_acceleration != nullptr)
    *r_acceleration = swing ? Vec3(m.a + m.alpha.cross(r) + m.w.cross(m.w.cross(r))) : m.a;
}

// ---- One curve ----

double deform_curve(const Params& params, std::span<const Vec3> rest, std::span<const double> arc,
                    std::span<const BlendedGuide> blended, const Vec3* root_target,
                    const CurveOutput& out) {
  const std::size_t n = rest.size();
  const bool keep_lengths = params.mode == DeformMode::SwingSlide ||
                            (params.mode == DeformMode::Translate && params.preserve_length);
  // §5: displaced into `before` when the lengths are preserved afterwards, else in place.
  const std::span<Vec3> displaced = keep_lengths ? out.before.first(n) : out.positions.first(n);
  for (std::size_t j = 0; j < n; ++j) displaced[j] = displace(params.mode, rest[j], blended[j]);
  if (root_target != nullptr && n > 0) attach_root(displaced, *root_target);
  if (keep_lengths) preserve_length(displaced, arc, blended, out.positions, out.length_condition);
  const double moved = params.tightening > 0
                           ? tighten(out.positions.first(n), blended, rest, params.tightening)
                           : 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    transport_motion(params.mode, blended[j], out.positions[j],
                     out.velocity.empty() ? nullptr : &out.velocity[j],
                     out.acceleration.empty() ? nullptr : &out.acceleration[j]);
  }
  return moved;
}

// ---- The whole deformer ----

Result deform(const CurveSet& groom_rest, const CurveSet& guides_rest, const CurveSet& guides_anim,
              const Capture& capture, const Params& params, std::span<const Vec3f> root_targets) {
  const int guides_num = guides_rest.curves_num();
  const std::span<const std::uint8_t> degenerate = capture.guide_degenerate;
  const std::vector<double> twist_rest = point_values(guides_rest, "twist", 1);
  const std::vector<double> twist_anim = point_values(guides_anim, "twist", 1);
  const std::vector<double> orient_rest = point_values(guides_rest, "orient", 4);
  const std::vector<double> orient_anim = point_values(guides_anim, "orient", 4);

  // Guides at rest (§4: identity rotations) and their rest parameters u = s / L.
  std::vector<GuideFrames> rest(guides_num);
  std::vector<std::vector<double>> rest_u(guides_num);
  for (int g = 0; g < guides_num; ++g) {
    if (degenerate[g]) continue;
    rest[g] = rest_state(points_of(guides_rest, g), params.extrapolation);
    for (const double s : rest[g].arc) rest_u[g].push_back(s / rest[g].length);
  }
  const auto neighbours = frame_neighbours(guides_rest, degenerate, params.frame_neighbors);
  const auto state_at = [&](std::span<const Vec3> positions, std::span<const double> orient) {
    return guide_states(guides_rest, positions, degenerate, rest, neighbours, orient_rest, orient,
                        twist_rest, twist_anim, params);
  };
  std::vector<Vec3> anim_positions;
  for (const Vec3f& p : guides_anim.positions()) anim_positions.push_back(p.cast<double>());
  const std::vector<GuideFrames> anim = state_at(anim_positions, orient_anim);

  // §6: the guides' motion from the neighbouring states.
  Result result;
  const std::vector<double> v = point_values(guides_anim, "v", 3);
  const std::vector<double> accel = point_values(guides_anim, "accel", 3);
  const std::vector<double> twist_rate = point_values(guides_anim, "twist_rate", 1);
  std::vector<std::vector<PointMotion>> motion(guides_num);
  if (!v.empty()) {
    const bool centred = !accel.empty();
    result.velocity_mode = centred ? VelocityMode::Centred : VelocityMode::Backward;
    const double h = 1.0 / params.fps;
    std::vector<Vec3> minus(anim_positions.size()), plus(anim_positions.size());
    for (std::size_t i = 0; i < anim_positions.size(); ++i) {
      const Vec3 vi(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
      const Vec3 ai =
          centred ? Vec3(accel[3 * i], accel[3 * i + 1], accel[3 * i + 2]) : Vec3::Zero();
      minus[i] = anim_positions[i] - h * vi + 0.5 * h * h * ai;
      plus[i] = anim_positions[i] + h * vi + 0.5 * h * h * ai;
    }
    // With `orient`, the neighbouring states keep the current orient (it has no rates).
    const std::vector<GuideFrames> before = state_at(minus, orient_anim);
    const std::vector<GuideFrames> after = state_at(plus, orient_anim);
    for (int g = 0; g < guides_num; ++g) {
      if (degenerate[g]) continue;
      const IndexRange pts = guides_rest.points(g);
      for (int j = 0; j < pts.size; ++j) {
        const int i = pts.start + j;
        PointMotion m;
        m.v = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
        const Quat& q = anim[g].rotations[j];
        const Vec3 back = log_rotation(q * before[g].rotations[j].conjugate());
        if (centred) {
          m.a = Vec3(accel[3 * i], accel[3 * i + 1], accel[3 * i + 2]);
          m.w = log_rotation(after[g].rotations[j] * before[g].rotations[j].conjugate()) / (2 * h);
          m.alpha = (log_rotation(after[g].rotations[j] * q.conjugate()) - back) / (h * h);
        } else {
          m.w = back / h;
        }
        if (!twist_rate.empty()) m.w += twist_rate[i] * anim[g].tangents[j];
        motion[g].push_back(m);
      }
    }
  }

  const bool has_twist = !twist_anim.empty();
  result.positions.resize(groom_rest.points_num());
  if (!v.empty()) {
    result.velocity.assign(groom_rest.points_num(), Vec3::Zero());
    if (!accel.empty()) result.acceleration.assign(groom_rest.points_num(), Vec3::Zero());
  }
  result.blended.resize(groom_rest.points_num());
  result.length_condition.assign(groom_rest.points_num(), 1.0);
  for (int c = 0; c < groom_rest.curves_num(); ++c) {
    const IndexRange pts = groom_rest.points(c);
    const std::vector<Vec3> p = points_of(groom_rest, c);
    const auto ids = capture.guides_of(c);
    if (ids.empty()) {
      for (int j = 0; j < pts.size; ++j) result.positions[pts.start + j] = p[j];
      continue;
    }
    const std::vector<double> weights(capture.weights_of(c).begin(), capture.weights_of(c).end());
    const std::vector<double> s = arc_lengths(p);
    const double curve_length = s.back();
    double blended_length = 0.0;
    for (std::size_t i = 0; i < ids.size(); ++i) blended_length += weights[i] * rest[ids[i]].length;
    const std::size_t lead = std::max_element(weights.begin(), weights.end()) - weights.begin();

    // §3: the blended guide at every point.
    const std::span<BlendedGuide> b(result.blended.data() + pts.start, pts.size);
    std::vector<GuideReading> now(ids.size());
    std::vector<double> twists(ids.size(), 0.0);
    for (int j = 0; j < pts.size; ++j) {
      Vec3 blended_rest = Vec3::Zero();
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const int g = ids[i];
        const double u = s[j] / rest[g].length;
        blended_rest += weights[i] * read_guide(rest_u[g], rest[g], {}, u).position;
        now[i] = read_guide(rest_u[g], anim[g], motion[g], u);
        const auto twist_at = [&](double at) {
          const auto [k, f] = segment_at(rest_u[g], std::min(at, 1.0));
          return anim[g].twist[k] + f * (anim[g].twist[k + 1] - anim[g].twist[k]);
        };
        if (has_twist) {
          twists[i] =
              guide_twist(twist_at, rest[g].length, curve_length, s[j], params.twist_extension);
        }
      }
      b[j] = blend_readings(weights, now, twists, lead);
      b[j].rest = blended_rest;
      b[j].twist += parameter_twist(params, s[j], blended_length, curve_length);
    }

    // §5 and §6.
    std::vector<Vec3> before(pts.size);
    const Vec3 target = root_targets.empty() ? Vec3::Zero() : Vec3(root_targets[c].cast<double>());
    CurveOutput out{
        .positions = std::span(result.positions).subspan(pts.start, pts.size),
        .before = before,
        .length_condition = std::span(result.length_condition).subspan(pts.start, pts.size)};
    if (!v.empty()) out.velocity = std::span(result.velocity).subspan(pts.start, pts.size);
    if (!accel.empty())
      out.acceleration = std::span(result.acceleration).subspan(pts.start, pts.size);
    deform_curve(params, p, s, b, root_targets.empty() ? nullptr : &target, out);
  }
  return result;
}

}  // namespace hair::reference
