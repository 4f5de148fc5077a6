#include "hair/guides.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <tuple>

#include "parallel.h"

namespace hair {
namespace {

constexpr int kTableSize = 17;
/// The finest extension table (entries), whatever its interpolation error.
constexpr int kMostTableEntries = 257;

/// A Houdini `orient` point attribute (x, y, z, w) as normalised quaternions.
void read_orient(const Attribute& a, std::span<Quatf> r_orient) {
  visit_numeric(a, [&](auto values) {
    for (std::size_t i = 0; i < r_orient.size(); ++i) {
      const auto q = [&](int c) { return static_cast<float>(values[4 * i + c]); };
      r_orient[i] = Quatf(q(3), q(0), q(1), q(2)).normalized();
    }
  });
}

using Mat3d = Eigen::Matrix3d;

/// Unit tangents per point: central differences, one-sided at the ends; a point within
/// 1e-9 L of its predecessor copies its predecessor's tangent.
void compute_tangents(std::span<const Vec3d> p, double length, std::span<Vec3d> r_t) {
  const int n = static_cast<int>(p.size());
  const double tiny = 1e-9 * length;
  for (int j = 0; j < n; ++j) {
    if (j > 0 && (p[j] - p[j - 1]).norm() <= tiny) {
      r_t[j] = r_t[j - 1];
      continue;
    }
    // Skip coincident neighbours so duplicated points do not zero the difference.
    int a = j;
    while (a > 0 && (p[a - 1] - p[j]).norm() <= tiny) --a;
    int b = j;
    while (b < n - 1 && (p[b + 1] - p[j]).norm() <= tiny) ++b;
    const Vec3d prev = a > 0 ? p[a - 1] : p[j];
    const Vec3d next = b < n - 1 ? p[b + 1] : p[j];
    Vec3d d = next - prev;
    if (d.norm() <= tiny) d = j > 0 ? r_t[j - 1] : Vec3d::UnitX();
    r_t[j] = d.normalized();
  }
}

/// The rest root frame: T, then a normal from the cross with the world axis least aligned.
Mat3d initial_frame(const Vec3d& t) {
  const Vec3d a = t.cwiseAbs();
  const Vec3d axis = (a.x() <= a.y() && a.x() <= a.z()) ? Vec3d::UnitX()
                     : (a.y() <= a.z())                 ? Vec3d::UnitY()
                                                        : Vec3d::UnitZ();
  const Vec3d n = t.cross(axis).normalized();
  Mat3d f;
  f.col(0) = t;
  f.col(1) = n;
  f.col(2) = t.cross(n);
  return f;
}

/// One step of the double reflection [Wang et al. 2008]: frame j from frame j - 1.
[[gnu::always_inline]] inline void propagate_step(std::span<const Vec3d> p,
                                                  std::span<const Vec3d> t, double tiny2,
                                                  std::span<Mat3d> r_frames, std::size_t j) {
  const Mat3d& f = r_frames[j - 1];
  const Vec3d v1 = p[j] - p[j - 1];
  const double c1 = v1.squaredNorm();
  if (c1 <= tiny2) {
    r_frames[j] = f;
    return;
  }
  const Vec3d r0 = f.col(1);
  const Vec3d t0 = f.col(0);
  const Vec3d rl = r0 - (2.0 / c1) * v1.dot(r0) * v1;
  const Vec3d tl = t0 - (2.0 / c1) * v1.dot(t0) * v1;
  const Vec3d v2 = t[j] - tl;
  const double c2 = v2.squaredNorm();
  Vec3d r1 = c2 > 1e-30 ? Vec3d(rl - (2.0 / c2) * v2.dot(rl) * v2) : rl;
  // Re-orthonormalise against drift.
  r1 = (r1 - r1.dot(t[j]) * t[j]).normalized();
  Mat3d next;
  next.col(0) = t[j];
  next.col(1) = r1;
  next.col(2) = t[j].cross(r1);
  r_frames[j] = next;
}

/// Propagates a frame along the points by double reflection.
void propagate_frames(std::span<const Vec3d> p, std::span<const Vec3d> t, double length,
                      std::span<Mat3d> r_frames) {
  const double tiny2 = (1e-9 * length) * (1e-9 * length);
  for (std::size_t j = 1; j < p.size(); ++j) propagate_step(p, t, tiny2, r_frames, j);
}

/// A guide whose frames propagate_frames_together steps, its frame 0 set.
struct FrameJob {
  std::span<const Vec3d> p, t;
  double length = 0.0;
  std::span<Mat3d> frames;
};

/// propagate_frames for several guides at once, a point of each in turn: each guide's frames
/// are a chain of dependent square roots and divisions, and stepping guides side by side lets
/// the chains overlap. The same operations per guide, so the same frames.
void propagate_frames_together(std::span<const FrameJob> jobs) {
  constexpr std::size_t kMostJobs = 8;
  HAIR_CHECK(jobs.size() <= kMostJobs);
  double tiny2[kMostJobs];
  std::size_t longest = 0;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    tiny2[k] = (1e-9 * jobs[k].length) * (1e-9 * jobs[k].length);
    longest = std::max(longest, jobs[k].p.size());
  }
  for (std::size_t j = 1; j < longest; ++j) {
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      if (j < jobs[k].p.size()) propagate_step(jobs[k].p, jobs[k].t, tiny2[k], jobs[k].frames, j);
    }
  }
}

/// Arc length along x(σ) = bσ + cσ² from σ0 to σ1 (5-point Gauss-Legendre).
double parabola_arc(const Vec3d& b, const Vec3d& c, double s0, double s1) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  const double mid = 0.5 * (s0 + s1);
  const double half = 0.5 * (s1 - s0);
  double sum = 0.0;
  for (int i = 0; i < 5; ++i) sum += w[i] * (b + 2.0 * c * (mid + half * x[i])).norm();
  return sum * half;
}

/// Fits the extension of one guide in one state and fills its σ table.
void fit_extension(std::span<const Vec3d> p, std::span<const double> s, double length, double max_u,
                   Extrapolation mode, GuideExtension& r_ext,
                   std::vector<Eigen::Vector2f>& r_table) {
  const int n = static_cast<int>(p.size());
  const Vec3d tip = p[n - 1];
  r_ext.tip = tip.cast<float>();
  r_ext.length = static_cast<float>(length);
  r_ext.table_size = 0;
  r_ext.step = 0.0f;
  // Last segment direction (skipping coincident points) for the linear case.
  Vec3d dir = Vec3d::Zero();
  for (int j = n - 2; j >= 0 && dir.isZero(); --j) {
    const Vec3d d = tip - p[j];
    if (d.norm() > 1e-9 * length) dir = d.normalized();
  }
  Vec3d b = dir;
  Vec3d c = Vec3d::Zero();
  if (mode == Extrapolation::Polynomial && n >= 3) {
    const int m = std::min(4, n);
    double a11 = 0, a12 = 0, a22 = 0;
    Vec3d r1 = Vec3d::Zero(), r2 = Vec3d::Zero();
    for (int j = n - m; j < n - 1; ++j) {
      const double sg = s[j] - length;  // negative along the guide
      const Vec3d d = p[j] - tip;
      a11 += sg * sg;
      a12 += sg * sg * sg;
      a22 += sg * sg * sg * sg;
      r1 += sg * d;
      r2 += sg * sg * d;
    }
    const double det = a11 * a22 - a12 * a12;
    if (std::abs(det) > 1e-12 * a11 * a22 && a11 > 0) {
      b = (a22 * r1 - a12 * r2) / det;
      c = (a11 * r2 - a12 * r1) / det;
      if (b.norm() < 1e-9) {  // degenerate fit: fall back to linear
        b = dir;
        c = Vec3d::Zero();
      }
    }
  }
  r_ext.b = b.cast<float>();
  r_ext.c = c.cast<float>();
  const double e_max = (max_u - 1.0) * length * 1.01;
  if (c.isZero() || e_max <= 0.0) {
    if (c.isZero() && b.norm() > 0) r_ext.b = b.normalized().cast<float>();
    return;  // linear: σ = e
  }
  // σ(e) on a uniform grid in e, by Newton on the arc length: 17 entries, or more where the
  // cubic Hermite between them would miss the point at arc length e by more than about 2e-7 L
  // (strongly curved guides read far past their tips); SPEC §3 asks for 1e-6 L.
  const double c_norm = c.norm();
  // Newton on the arc from (σ0, x'(σ0)) to the σ a further arc length `ahead` on, started from
  // the second-order Taylor step of σ(e) (dσ/de = 1 / |x'|, d²σ/de² = -x'.x'' / |x'|^4 with
  // x' = b + 2cσ, x'' = 2c). An iteration that moved σ by δ leaves an error of at most
  // |c| δ² / |x'| (the arc's second derivative over twice its first), so it stops once that
  // bound is below 1e-13 (1 + |σ|), without a further iteration to see it.
  const auto advance = [&](double sigma0, double ahead) {
    const Vec3d rate = b + 2.0 * c * sigma0;
    const double speed = rate.norm();
    const double bend = -rate.dot(2.0 * c) / (speed * speed * speed * speed);
    double trial = sigma0 + ahead / speed + 0.5 * bend * ahead * ahead;
    for (int it = 0; it < 6; ++it) {
      const double e = parabola_arc(b, c, sigma0, trial);
      const double trial_speed = (b + 2.0 * c * trial).norm();
      const double delta = (e - ahead) / trial_speed;
      trial -= delta;
      if (c_norm * delta * delta < 1e-13 * trial_speed * (1.0 + std::abs(trial))) break;
    }
    return trial;
  };
  std::array<double, kMostTableEntries> sigmas;
  std::array<double, kMostTableEntries> rates;  // d sigma / de = 1 / |x'(sigma)|
  int size = kTableSize;
  double step = e_max / (size - 1);
  sigmas[0] = 0.0;
  rates[0] = 1.0 / b.norm();
  for (int m = 1; m < size; ++m) {
    sigmas[m] = advance(sigmas[m - 1], step);
    rates[m] = 1.0 / (b + 2.0 * c * sigmas[m]).norm();
  }
  while (size < kMostTableEntries) {
    // Cubic Hermite misses sigma by at most step^4 max|d4 sigma / de4| / 384; the table's
    // fourth differences estimate step^4 d4 sigma / de4 (taken twice, for safety), and |x'|
    // turns an error in sigma into one in position.
    double worst = 0.0;
    for (int m = 2; m + 2 < size; ++m) {
      const double d4 = sigmas[m - 2] - 4.0 * sigmas[m - 1] + 6.0 * sigmas[m] -
                        4.0 * sigmas[m + 1] + sigmas[m + 2];
      worst = std::max(worst, std::abs(d4) / rates[m]);
    }
    if (worst / 192.0 <= 2e-7 * length) break;
    // Halve the step: the entries stay, the midpoints between them are added.
    for (int m = size - 1; m > 0; --m) {
      sigmas[2 * m] = sigmas[m];
      rates[2 * m] = rates[m];
    }
    step *= 0.5;
    size = 2 * size - 1;
    for (int m = 1; m < size; m += 2) {
      sigmas[m] = advance(sigmas[m - 1], step);
      rates[m] = 1.0 / (b + 2.0 * c * sigmas[m]).norm();
    }
  }
  r_ext.table_offset = static_cast<int>(r_table.size());
  r_ext.table_size = size;
  r_ext.step = static_cast<float>(step);
  for (int m = 0; m < size; ++m) {
    r_table.emplace_back(static_cast<float>(sigmas[m]), static_cast<float>(rates[m]));
  }
}

std::string id_list(const std::vector<int>& ids) {
  std::ostringstream out;
  for (std::size_t i = 0; i < ids.size() && i < 10; ++i) out << (i ? ", " : "") << ids[i];
  if (ids.size() > 10) out << " and " << ids.size() - 10 << " more";
  return out.str();
}

/// Per guide a table of bins over u: bin b holds the last segment start a whose u is at most
/// b / bins - 1e-5, and the u of the point after it (+inf when that is the tip). A parameter u
/// in [0, 1) of bin floor(u bins) — rounding included — lies at or past that start. The bins
/// are made fine enough (from 2 (points - 1) up to 16 times that, at most 8192) that each holds
/// at most one further segment start: u's segment is then a + (u >= next). A guide for which no
/// such size exists (zero-length segments, very uneven spacing) is flagged to walk instead.
void fill_segment_table(GuideRest& rest) {
  const int guides_num = rest.guides_num();
  rest.segment_table_offsets.assign(guides_num + 1, 0);
  rest.segment_walk.assign(guides_num, 0);
  rest.segment_table.clear();
  rest.segment_next.clear();
  const auto fill = [&](IndexRange pts, int bins, bool check) {
    const float* u = rest.u.data() + pts.start;
    const int last = pts.size - 1;
    int a = 0;
    for (int b = 0; b < bins; ++b) {
      const double threshold = double(b) / bins - 1e-5;
      while (a + 1 < last && double(u[a + 1]) <= threshold) ++a;
      if (check) {
        // Segment starts past a that a u of this bin can reach.
        int reach = 0;
        for (int k = a + 1; k < last && double(u[k]) <= double(b + 1) / bins + 1e-5; ++k) ++reach;
        if (reach > 1) return false;
      }
      rest.segment_table.push_back(a);
      rest.segment_next.push_back(a + 1 < last ? u[a + 1] : std::numeric_limits<float>::infinity());
    }
    return true;
  };
  for (int g = 0; g < guides_num; ++g) {
    const IndexRange pts = rest.points(g);
    const int base = std::max(1, 2 * (pts.size - 1));
    const std::size_t mark = rest.segment_table.size();
    bool exact = false;
    for (int bins = base; !exact && bins <= std::min(16 * base, std::max(base, 8192)); bins *= 2) {
      rest.segment_table.resize(mark);
      rest.segment_next.resize(mark);
      exact = fill(pts, bins, true);
    }
    if (!exact) {
      rest.segment_table.resize(mark);
      rest.segment_next.resize(mark);
      fill(pts, base, false);
      rest.segment_walk[g] = 1;
    }
    rest.segment_table_offsets[g + 1] = static_cast<int>(rest.segment_table.size());
  }
}

}  // namespace

void pack_guide_state(std::span<const float> u, GuideState& state) {
  const std::size_t n = state.positions.size();
  HAIR_CHECK_EQ(u.size(), n);
  state.points4.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f& p = state.positions[i];
    state.points4[i] = Eigen::Vector4f(p.x(), p.y(), p.z(), u[i]);
  }
}

GuideRest prepare_guides_rest(const CurveSet& guides_rest, const Capture& capture,
                              const Params& params) {
  GuideRest rest;
  const int guides_num = guides_rest.curves_num();
  HAIR_CHECK_EQ(capture.guides_num(), guides_num);
  rest.offsets.assign(guides_rest.offsets().begin(), guides_rest.offsets().end());
  const int points_num = guides_rest.points_num();
  rest.u.assign(points_num, 0.0f);
  rest.inv_du.assign(points_num, 0.0f);
  rest.length.assign(guides_num, 0.0f);
  rest.degenerate = capture.guide_degenerate;
  rest.frames.assign(points_num, Mat3d::Identity());
  rest.neighbor_offsets = capture.frame_neighbor_offsets;
  rest.neighbors = capture.frame_neighbors;
  rest.max_u = capture.guide_max_u;
  rest.neighbor_spacing.assign(guides_num, 0.0);

  const auto positions = guides_rest.positions();
  for (int g = 0; g < guides_num; ++g) {
    if (rest.degenerate[g]) continue;
    const IndexRange pts = rest.points(g);
    double s = 0.0;
    std::vector<double> arc(pts.size, 0.0);
    for (int j = 1; j < pts.size; ++j) {
      s += (positions[pts.start + j] - positions[pts.start + j - 1]).cast<double>().norm();
      arc[j] = s;
    }
    rest.length[g] = static_cast<float>(s);
    for (int j = 0; j < pts.size; ++j) rest.u[pts.start + j] = static_cast<float>(arc[j] / s);
    rest.u[pts.last()] = 1.0f;
    for (int j = 0; j + 1 < pts.size; ++j) {
      const float du = rest.u[pts.start + j + 1] - rest.u[pts.start + j];
      rest.inv_du[pts.start + j] = du > 0.0f ? 1.0f / du : 0.0f;
    }
    std::vector<Vec3d> p(pts.size), t(pts.size);
    for (int j = 0; j < pts.size; ++j) p[j] = positions[pts.start + j].cast<double>();
    compute_tangents(p, s, t);
    std::span<Mat3d> frames(rest.frames.data() + pts.start, pts.size);
    frames[0] = initial_frame(t[0]);
    propagate_frames(p, t, s, frames);
    // Mean distance from this guide's root to its frame neighbours' roots.
    double sum = 0.0;
    int n = 0;
    for (int k = rest.neighbor_offsets[g]; k < rest.neighbor_offsets[g + 1]; ++k) {
      const int other = rest.neighbors[k];
      if (other == g) continue;
      sum += (positions[rest.offsets[other]] - positions[pts.start]).cast<double>().norm();
      ++n;
    }
    rest.neighbor_spacing[g] = n > 0 && sum > 0 ? sum / n : s;
  }
  if (const Attribute* orient = guides_rest.point_attributes().find("orient")) {
    if (orient->is_array() || !orient->is_numeric() || orient->tuple_size() != 4) {
      throw InputError("guide point attribute 'orient' must be 4 floats (x, y, z, w)");
    }
    rest.orient.resize(points_num);
    read_orient(*orient, rest.orient);
  }
  if (const Attribute* tw = guides_rest.point_attributes().find("twist");
      tw != nullptr && tw->is_numeric() && !tw->is_array() && tw->tuple_size() == 1) {
    rest.twist.resize(points_num);
    copy_as_floats(*tw, rest.twist);
  }
  // The rest state: identity rotations, rest extensions.
  rest.state.rotation_dots.assign(points_num, 1.0f);
  rest.state.positions.assign(positions.begin(), positions.end());
  rest.state.rotations.assign(points_num, Quatf::Identity());
  rest.state.rotations_precise.assign(points_num, Eigen::Quaterniond::Identity());
  rest.state.tangents.assign(points_num, Vec3f::UnitX());
  rest.state.extensions.assign(guides_num, GuideExtension());
  for (int g = 0; g < guides_num; ++g) {
    if (rest.degenerate[g]) continue;
    const IndexRange pts = rest.points(g);
    std::vector<Vec3d> p(pts.size);
    std::vector<double> arc(pts.size);
    for (int j = 0; j < pts.size; ++j) {
      p[j] = positions[pts.start + j].cast<double>();
      arc[j] = double(rest.u[pts.start + j]) * rest.length[g];
      rest.state.tangents[pts.start + j] = rest.frames[pts.start + j].col(0).cast<float>();
    }
    fit_extension(p, arc, rest.length[g], rest.max_u[g], params.extrapolation,
                  rest.state.extensions[g], rest.state.sigma_table);
  }
  pack_guide_state(rest.u, rest.state);
  fill_segment_table(rest);
  return rest;
}

void check_guides_anim(const CurveSet& guides_rest, const CurveSet& guides_anim) {
  if (guides_anim.curves_num() != guides_rest.curves_num()) {
    throw InputError("the animated guides have " + std::to_string(guides_anim.curves_num()) +
                     " curves, the rest guides " + std::to_string(guides_rest.curves_num()));
  }
  for (int g = 0; g < guides_rest.curves_num(); ++g) {
    if (guides_anim.points(g).size != guides_rest.points(g).size) {
      throw InputError("guide " + std::to_string(g) + " has " +
                       std::to_string(guides_anim.points(g).size) + " points, at rest " +
                       std::to_string(guides_rest.points(g).size));
    }
  }
  const auto point_of = [&](int p, int& r_guide) {
    const auto offs = guides_anim.offsets();
    r_guide = static_cast<int>(std::upper_bound(offs.begin(), offs.end(), p) - offs.begin()) - 1;
    return p - offs[r_guide];
  };
  const auto positions = guides_anim.positions();
  for (int p = 0; p < guides_anim.points_num(); ++p) {
    if (!positions[p].allFinite()) {
      int g = 0;
      const int j = point_of(p, g);
      throw InputError("guide " + std::to_string(g) + ", point " + std::to_string(j) +
                       ": attribute 'P' is not finite");
    }
  }
  for (const char* name : {"v", "accel", "twist", "twist_rate", "orient"}) {
    const Attribute* a = guides_anim.point_attributes().find(name);
    if (a == nullptr || !a->is_numeric() || a->is_array()) continue;
    const int k = a->tuple_size();
    visit_numeric(*a, [&](auto values) {
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (std::isfinite(static_cast<double>(values[i]))) continue;
        int g = 0;
        const int j = point_of(static_cast<int>(i / k), g);
        throw InputError("guide " + std::to_string(g) + ", point " + std::to_string(j) +
                         ": attribute '" + name + "' is not finite");
      }
    });
  }
  const bool orient_rest = guides_rest.point_attributes().contains("orient");
  const bool orient_anim = guides_anim.point_attributes().contains("orient");
  if (orient_rest != orient_anim) {
    throw InputError(std::string("the guides carry 'orient' only ") +
                     (orient_rest ? "at rest" : "when animated") +
                     "; it must be on both or neither");
  }
}

namespace {

/// prepare_guides_state, or without what only positions past the tips need (frames_only).
void prepare_state(const GuideRest& rest, std::span<const Vec3d> positions,
                   std::span<const Quatf> orient, std::span<const float> twist,
                   const Params& params, bool frames_only, GuideState& r_state,
                   std::vector<std::string>* r_warnings) {
  const int guides_num = rest.guides_num();
  const std::size_t points_num = rest.u.size();
  HAIR_CHECK_EQ(positions.size(), points_num);
  r_state.positions.resize(points_num);
  r_state.tangents.resize(points_num);
  r_state.rotations.resize(points_num);
  r_state.rotations_precise.resize(points_num);
  r_state.extensions.resize(guides_num);
  if (twist.empty()) {
    r_state.twist.clear();
  } else {
    r_state.twist.assign(twist.begin(), twist.end());
  }
  const bool use_orient = !orient.empty() && !rest.orient.empty();

  // Per guide: tables are built into per-guide slots, then concatenated in guide order so the
  // result does not depend on the thread schedule.
  std::vector<std::vector<Eigen::Vector2f>>& tables = r_state.guide_tables;
  tables.resize(guides_num);
  std::vector<std::uint8_t>& flat_neighborhood = r_state.flat_neighborhood;
  flat_neighborhood.assign(guides_num, 0);
  // Working buffers, one range per guide: sized once, so no thread ever allocates in later
  // frames, however the guides are scheduled.
  r_state.work_positions.resize(points_num);
  r_state.work_tangents.resize(points_num);
  r_state.work_arc.resize(points_num);
  r_state.work_frames.resize(points_num);
  if (!frames_only) {
    r_state.points4.resize(points_num);
    r_state.rotation_dots.resize(points_num);
  }
  // A guide's spans of the working buffers.
  const auto spans_of = [&](int g) {
    const IndexRange pts = rest.points(g);
    return std::tuple(pts, std::span<Vec3d>(r_state.work_positions.data() + pts.start, pts.size),
                      std::span<Vec3d>(r_state.work_tangents.data() + pts.start, pts.size),
                      std::span<double>(r_state.work_arc.data() + pts.start, pts.size),
                      std::span<Mat3d>(r_state.work_frames.data() + pts.start, pts.size));
  };
  // Up to the root frame: positions, arc lengths, tangents, and the root frame (or, from orient,
  // the rotations). Returns the guide's length.
  const auto begin_guide = [&](int g) {
    const auto [pts, p, t, arc, frames] = spans_of(g);
    double s = 0.0;
    for (int j = 0; j < pts.size; ++j) {
      p[j] = positions[pts.start + j];
      if (j > 0) s += (p[j] - p[j - 1]).norm();
      arc[j] = s;
    }
    const double length = s > 0 ? s : rest.length[g];
    compute_tangents(p, length, t);
    if (use_orient) {
      for (int j = 0; j < pts.size; ++j) {
        Quatf q = (orient[pts.start + j] * rest.orient[pts.start + j].conjugate()).normalized();
        // Keep neighbouring quaternions in the same hemisphere so they interpolate.
        if (j > 0 && q.coeffs().dot(r_state.rotations[pts.start + j - 1].coeffs()) < 0)
          q.coeffs() = -q.coeffs();
        r_state.rotations[pts.start + j] = q;
        r_state.rotations_precise[pts.start + j] = q.cast<double>();
      }
      return length;
    }
    // Best-fit rotation of the neighbourhood's roots and root tangents.
    Vec3d c_rest = Vec3d::Zero(), c_anim = Vec3d::Zero();
    int n = 0;
    for (int k = rest.neighbor_offsets[g]; k < rest.neighbor_offsets[g + 1]; ++k) {
      const int o = rest.neighbors[k];
      c_rest += rest.state.positions[rest.offsets[o]].cast<double>();
      c_anim += positions[rest.offsets[o]];
      ++n;
    }
    c_rest /= n;
    c_anim /= n;
    const double lambda = 0.01 * rest.neighbor_spacing[g] * rest.neighbor_spacing[g];
    Mat3d cov = Mat3d::Zero();
    for (int k = rest.neighbor_offsets[g]; k < rest.neighbor_offsets[g + 1]; ++k) {
      const int o = rest.neighbors[k];
      const int root = rest.offsets[o];
      const Vec3d r = rest.state.positions[root].cast<double>() - c_rest;
      const Vec3d ra = positions[root] - c_anim;
      cov += ra * r.transpose();
      // Root tangent of the neighbour, at rest and now.
      const Vec3d t_rest = rest.frames[root].col(0);
      const Vec3d t_anim =
          o == g ? t[0]
                 : (positions[std::min(root + 1, rest.offsets[o + 1] - 1)] - positions[root])
                       .normalized();
      if (t_anim.allFinite()) cov += lambda * t_anim * t_rest.transpose();
    }
    Eigen::JacobiSVD<Mat3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3d m = Mat3d::Identity();
    const Eigen::Vector3d sv = svd.singularValues();
    if (sv(1) < 1e-6 * sv(0) || !(sv(0) > 0)) {
      flat_neighborhood[g] = 1;
    } else {
      Mat3d d = Mat3d::Identity();
      d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
      m = svd.matrixU() * d * svd.matrixV().transpose();
    }
    // Anim root frame: M applied to the rest root frame, then the smallest rotation that brings
    // its tangent onto the animated root tangent.
    Mat3d f0 = m * rest.frames[pts.start];
    const Vec3d from = f0.col(0);
    const Vec3d to = t[0];
    const double cosine = std::clamp(from.dot(to), -1.0, 1.0);
    Mat3d align;
    if (cosine < -1.0 + 1e-12) {
      align = Eigen::AngleAxisd(M_PI, f0.col(1)).toRotationMatrix();
    } else {
      align = Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
    }
    frames[0] = align * f0;
    frames[0].col(0) = to;
    return length;
  };
  // After the frames: the rest-to-anim rotations, the tangents, the extension.
  const auto finish_guide = [&](int g, double length) {
    const auto [pts, p, t, arc, frames] = spans_of(g);
    if (!use_orient) {
      Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
      for (int j = 0; j < pts.size; ++j) {
        Eigen::Quaterniond q(Mat3d(frames[j] * rest.frames[pts.start + j].transpose()));
        q.normalize();
        if (j > 0 && q.coeffs().dot(previous.coeffs()) < 0) q.coeffs() = -q.coeffs();
        r_state.rotations_precise[pts.start + j] = q;
        r_state.rotations[pts.start + j] = q.cast<float>();
        previous = q;
      }
    }
    for (int j = 0; j < pts.size; ++j) r_state.tangents[pts.start + j] = t[j].cast<float>();
    if (frames_only) return;
    tables[g].clear();
    fit_extension(p, arc, length, rest.max_u[g], params.extrapolation, r_state.extensions[g],
                  tables[g]);
  };
  parallel_for(guides_num, 16, [&](int begin, int end) {
    // Guides a few at a time, their frames propagated side by side (propagate_frames_together).
    constexpr int kTogether = 4;
    for (int group = begin; group < end; group += kTogether) {
      const int group_end = std::min(end, group + kTogether);
      FrameJob jobs[kTogether];
      double lengths[kTogether];
      int jobs_num = 0;
      for (int g = group; g < group_end; ++g) {
        if (rest.degenerate[g]) continue;
        lengths[g - group] = begin_guide(g);
        if (use_orient) continue;
        const auto [pts, p, t, arc, frames] = spans_of(g);
        jobs[jobs_num++] = {p, t, lengths[g - group], frames};
      }
      propagate_frames_together(std::span<const FrameJob>(jobs, jobs_num));
      for (int g = group; g < group_end; ++g) {
        if (rest.degenerate[g]) {
          // No curve reads it; its values are defined all the same (as at rest).
          for (const int i : rest.points(g)) {
            r_state.rotations[i] = Quatf::Identity();
            r_state.rotations_precise[i] = Eigen::Quaterniond::Identity();
            r_state.tangents[i] = Vec3f::UnitX();
          }
        } else {
          finish_guide(g, lengths[g - group]);
        }
        // Every guide's points in float, and (for the blend) packed with their rest u and the
        // dot products of neighbouring rotations.
        const IndexRange pts = rest.points(g);
        for (const int i : pts) r_state.positions[i] = positions[i].cast<float>();
        if (frames_only) continue;
        for (const int i : pts) {
          const Vec3f& x = r_state.positions[i];
          r_state.points4[i] = Eigen::Vector4f(x.x(), x.y(), x.z(), rest.u[i]);
          r_state.rotation_dots[i] =
              i + 1 < pts.one_after_last()
                  ? r_state.rotations[i].coeffs().dot(r_state.rotations[i + 1].coeffs())
                  : 1.0f;
        }
      }
    }
  });
  if (frames_only) return;
  r_state.sigma_table.clear();
  for (int g = 0; g < guides_num; ++g) {
    if (r_state.extensions[g].table_size > 0) {
      r_state.extensions[g].table_offset = static_cast<int>(r_state.sigma_table.size());
      r_state.sigma_table.insert(r_state.sigma_table.end(), tables[g].begin(), tables[g].end());
    }
  }
  if (r_warnings != nullptr) {
    std::vector<int> flat;
    for (int g = 0; g < guides_num; ++g) {
      if (flat_neighborhood[g]) flat.push_back(g);
    }
    if (!flat.empty()) {
      r_warnings->push_back(
          "guides whose neighbourhood gives no rotation (collinear or single "
          "roots) use the identity root rotation: " +
          id_list(flat));
    }
  }
}

}  // namespace

void prepare_guides_state(const GuideRest& rest, std::span<const Vec3d> positions,
                          std::span<const Quatf> orient, std::span<const float> twist,
                          const Params& params, GuideState& r_state,
                          std::vector<std::string>* r_warnings) {
  prepare_state(rest, positions, orient, twist, params, false, r_state, r_warnings);
}

void prepare_guide_frames(const GuideRest& rest, std::span<const Vec3d> positions,
                          std::span<const Quatf> orient, std::span<const float> twist,
                          const Params& params, GuideState& r_state) {
  prepare_state(rest, positions, orient, twist, params, true, r_state, nullptr);
}

void prepare_guides_anim(const GuideRest& rest, const CurveSet& guides_anim, const Params& params,
                         GuideState& r_state, std::vector<std::string>* r_warnings) {
  std::vector<Quatf>& orient = r_state.input_orient;
  orient.clear();
  if (!rest.orient.empty()) {
    const Attribute* a = guides_anim.point_attributes().find("orient");
    HAIR_CHECK(a != nullptr && a->tuple_size() == 4);
    orient.resize(guides_anim.points_num());
    read_orient(*a, orient);
  }
  std::vector<float>& twist = r_state.input_twist;
  twist.clear();
  if (const Attribute* a = guides_anim.point_attributes().find("twist");
      a != nullptr && a->is_numeric() && !a->is_array() && a->tuple_size() == 1) {
    twist.resize(guides_anim.points_num());
    copy_as_floats(*a, twist);
    if (!rest.twist.empty()) {
      for (std::size_t i = 0; i < twist.size(); ++i) twist[i] -= rest.twist[i];  // anim minus rest
    }
  }
  std::vector<Vec3d>& positions = r_state.input_positions;
  positions.resize(guides_anim.points_num());
  for (int i = 0; i < guides_anim.points_num(); ++i)
    positions[i] = guides_anim.positions()[i].cast<double>();
  prepare_guides_state(rest, positions, orient, twist, params, r_state, r_warnings);
}

GuideSample sample_guide(const GuideRest& rest, const GuideState& state, int g, float u) {
  const IndexRange pts = rest.points(g);
  GuideSample out;
  const float twist_tip = state.twist.empty() ? 0.0f : state.twist[pts.last()];
  if (u >= 1.0f) {
    const GuideExtension& ext = state.extensions[g];
    if (u == 1.0f || pts.size < 2) {
      out.position = state.positions[pts.last()];
      out.tangent = state.tangents[pts.last()];
    } else {
      extension_point(state, g, (u - 1.0f) * ext.length, out.position, out.tangent);
    }
    out.rotation = state.rotations[pts.last()];
    out.twist = twist_tip;
    out.extended = u > 1.0f;
    out.segment = pts.last();
    out.fraction = 0.0f;
    return out;
  }
  // Segment k with u_k <= u < u_{k+1} (the last such k, at most the one before the tip): from
  // the guide's segment table, one step on (or a walk, for guides flagged to walk).
  const int table = rest.segment_table_offsets[g];
  const int bins = rest.segment_table_offsets[g + 1] - table;
  const int bin = std::clamp(static_cast<int>(u * float(bins)), 0, bins - 1);
  int k = rest.segment_table[table + bin];
  if (rest.segment_walk[g]) {
    while (k + 2 < pts.size && u >= rest.u[pts.start + k + 1]) ++k;
  } else if (u >= rest.segment_next[table + bin]) {
    ++k;
  }
  const int a = pts.start + k;
  // inv_du is 0 for a zero-length segment: its start.
  const float f = std::clamp((u - rest.u[a]) * rest.inv_du[a], 0.0f, 1.0f);
  out.position = state.positions[a] + f * (state.positions[a + 1] - state.positions[a]);
  const Vec3f t = state.tangents[a] + f * (state.tangents[a + 1] - state.tangents[a]);
  out.tangent = t.normalized();
  Eigen::Vector4f q = state.rotations[a].coeffs() +
                      f * (state.rotations[a + 1].coeffs() - state.rotations[a].coeffs());
  out.rotation.coeffs() = q.normalized();
  out.twist =
      state.twist.empty() ? 0.0f : state.twist[a] + f * (state.twist[a + 1] - state.twist[a]);
  out.extended = false;
  out.segment = a;
  out.fraction = f;
  return out;
}

}  // namespace hair
