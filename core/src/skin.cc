#include "hair/skin.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

#include "parallel.h"
#include "spatial_index.h"

namespace hair {
namespace {

/// Closest point on triangle abc to p [Ericson, Real-Time Collision Detection, 5.1.5]; returns
/// barycentric (u, v) with point = (1-u-v) a + u b + v c.
Eigen::Vector2d closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b,
                                    const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {0, 0};
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {d1 / (d1 - d3), 0};
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {0, d2 / (d2 - d6)};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  return {vb * denom, vc * denom};
}

Vec3d bilinear(const Vec3d* q, double u, double v) {
  return (1 - u) * (1 - v) * q[0] + u * (1 - v) * q[1] + u * v * q[2] + (1 - u) * v * q[3];
}

/// (u, v) of the bilinear patch point nearest x, by Newton from a start.
Eigen::Vector2d invert_bilinear(const Vec3d* q, const Vec3d& x, Eigen::Vector2d uv) {
  for (int it = 0; it < 20; ++it) {
    const double u = uv.x(), v = uv.y();
    const Vec3d r = bilinear(q, u, v) - x;
    const Vec3d du = (1 - v) * (q[1] - q[0]) + v * (q[2] - q[3]);
    const Vec3d dv = (1 - u) * (q[3] - q[0]) + u * (q[2] - q[1]);
    Eigen::Matrix2d j;
    j << du.dot(du), du.dot(dv), du.dot(dv), dv.dot(dv);
    const Eigen::Vector2d g(du.dot(r), dv.dot(r));
    if (std::abs(j.determinant()) < 1e-30) break;
    const Eigen::Vector2d step = j.inverse() * g;
    uv = (uv - step).cwiseMax(0.0).cwiseMin(1.0);
    if (step.norm() < 1e-12) break;
  }
  return uv;
}

/// One triangle of the fan-triangulated skin.
struct Triangle {
  int prim;
  int corner;  // fan triangle (0, corner, corner + 1) of the polygon
};

Vec3d corner_pos(const Mesh& m, std::span<const Vec3f> pos, int prim, int k) {
  return pos[m.corner_points()[m.face_offsets()[prim] + k]].cast<double>();
}

/// Which fan triangle of the polygon holds the attachment (quads: u >= v is triangle 0-1-2).
int containing_corner(int corners, const Eigen::Vector2f& uv) {
  if (corners == 4) return uv.x() >= uv.y() ? 1 : 2;
  return 1;
}

}  // namespace

SkinBinding bind_roots(const CurveSet& groom_rest, const Mesh& skin) {
  if (skin.faces_num() == 0) throw InputError("the skin has no polygons", InputError::Input::Skin);
  std::vector<Triangle> tris;
  std::vector<Vec3d> centroids;
  double reach = 0.0;  // largest centroid-to-vertex distance
  const auto pos = skin.positions();
  for (int f = 0; f < skin.faces_num(); ++f) {
    const int n = skin.face_corners(f).size;
    if (n > 4) {
      throw InputError("skin polygon " + std::to_string(f) + " has " + std::to_string(n) +
                           " vertices; skin binding supports triangles and quads",
                       InputError::Input::Skin);
    }
    for (int k = 1; k + 1 < n; ++k) {
      const Vec3d a = corner_pos(skin, pos, f, 0), b = corner_pos(skin, pos, f, k),
                  c = corner_pos(skin, pos, f, k + 1);
      const Vec3d centroid = (a + b + c) / 3.0;
      reach =
          std::max({reach, (a - centroid).norm(), (b - centroid).norm(), (c - centroid).norm()});
      tris.push_back({f, k});
      centroids.push_back(centroid);
    }
  }
  std::vector<int> ids(tris.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(i);
  const SpatialIndex index(centroids, ids);

  SkinBinding binding;
  const int curves_num = groom_rest.curves_num();
  binding.prim.assign(curves_num, -1);
  binding.uv.assign(curves_num, Eigen::Vector2f::Zero());
  const auto roots = groom_rest.positions();
  parallel_for(curves_num, 256, [&](int begin, int end) {
    std::vector<Neighbor> near;
    for (int c = begin; c < end; ++c) {
      const IndexRange pts = groom_rest.points(c);
      if (pts.size == 0) continue;
      const Vec3d p = roots[pts.start].cast<double>();
      if (!p.allFinite()) continue;
      // A bound from the nearest centroids, then every triangle that could beat it.
      index.nearest(p, 8, near);
      double best = std::numeric_limits<double>::infinity();
      for (const Neighbor& nb : near) {
        const Triangle& t = tris[nb.index];
        const Vec3d a = corner_pos(skin, pos, t.prim, 0),
                    b = corner_pos(skin, pos, t.prim, t.corner),
                    cc = corner_pos(skin, pos, t.prim, t.corner + 1);
        const Eigen::Vector2d uv = closest_on_triangle(p, a, b, cc);
        best = std::min(best, ((1 - uv.x() - uv.y()) * a + uv.x() * b + uv.y() * cc - p).norm());
      }
      index.radius_search(p, best + reach + 1e-12, near);
      int best_tri = -1;
      double best_dist = std::numeric_limits<double>::infinity();
      Eigen::Vector2d best_uv(0, 0);
      for (const Neighbor& nb : near) {
        const Triangle& t = tris[nb.index];
        const Vec3d a = corner_pos(skin, pos, t.prim, 0),
                    b = corner_pos(skin, pos, t.prim, t.corner),
                    cc = corner_pos(skin, pos, t.prim, t.corner + 1);
        const Eigen::Vector2d uv = closest_on_triangle(p, a, b, cc);
        const double d = ((1 - uv.x() - uv.y()) * a + uv.x() * b + uv.y() * cc - p).norm();
        const bool better = d < best_dist || (d == best_dist && best_tri >= 0 &&
                                              tris[nb.index].prim < tris[best_tri].prim);
        if (better) {
          best_dist = d;
          best_tri = nb.index;
          best_uv = uv;
        }
      }
      const Triangle& t = tris[best_tri];
      binding.prim[c] = t.prim;
      const int corners = skin.face_corners(t.prim).size;
      if (corners == 3) {
        binding.uv[c] = best_uv.cast<float>();
      } else {
        // Express the point as bilinear (u, v) on the quad.
        Vec3d q[4];
        for (int k = 0; k < 4; ++k) q[k] = corner_pos(skin, pos, t.prim, k);
        const double w0 = 1 - best_uv.x() - best_uv.y();
        const Vec3d x = w0 * q[0] + best_uv.x() * q[t.corner] + best_uv.y() * q[t.corner + 1];
        // Start: triangle 0-1-2 covers u >= v, triangle 0-2-3 covers v >= u.
        const Eigen::Vector2d start = t.corner == 1
                                          ? Eigen::Vector2d(best_uv.x() + best_uv.y(), best_uv.y())
                                          : Eigen::Vector2d(best_uv.x(), best_uv.x() + best_uv.y());
        binding.uv[c] = invert_bilinear(q, x, start).cast<float>();
      }
    }
  });
  return binding;
}

SkinBinding read_skin_binding(const CurveSet& groom, const Mesh& skin) {
  const Attribute* prim = groom.curve_attributes().find("skinprim");
  const Attribute* uv = groom.curve_attributes().find("skinprimuv");
  SkinBinding binding;
  if (prim == nullptr && uv == nullptr) return binding;
  if (prim == nullptr || uv == nullptr) {
    throw InputError("the groom has only one of prim attributes 'skinprim' and 'skinprimuv'");
  }
  if (prim->is_array() || prim->tuple_size() != 1 ||
      !(prim->type() == AttrType::Int32 || prim->type() == AttrType::Int64)) {
    throw InputError("prim attribute 'skinprim' must be one integer per curve");
  }
  if (uv->is_array() || uv->tuple_size() < 2 ||
      !(uv->type() == AttrType::Float32 || uv->type() == AttrType::Float64)) {
    throw InputError("prim attribute 'skinprimuv' must be two floats per curve");
  }
  const int curves_num = groom.curves_num();
  binding.prim.resize(curves_num);
  binding.uv.resize(curves_num);
  for (int c = 0; c < curves_num; ++c) {
    const std::int64_t p = prim->type() == AttrType::Int32 ? prim->values<std::int32_t>()[c]
                                                           : prim->values<std::int64_t>()[c];
    if (p < 0 || p >= skin.faces_num()) {
      throw InputError("curve " + std::to_string(c) + ": 'skinprim' " + std::to_string(p) +
                       " is not a polygon of the skin (" + std::to_string(skin.faces_num()) +
                       " polygons)");
    }
    if (skin.face_corners(static_cast<int>(p)).size > 4) {
      throw InputError("curve " + std::to_string(c) + ": skin polygon " + std::to_string(p) +
                       " has more than 4 vertices");
    }
    binding.prim[c] = static_cast<int>(p);
    const int k = uv->tuple_size();
    for (int i = 0; i < 2; ++i) {
      const double v = uv->type() == AttrType::Float32 ? uv->values<float>()[c * k + i]
                                                       : uv->values<double>()[c * k + i];
      if (!std::isfinite(v))
        throw InputError("curve " + std::to_string(c) + ": 'skinprimuv' is not finite");
      binding.uv[c][i] = static_cast<float>(v);
    }
  }
  return binding;
}

void write_skin_binding(const SkinBinding& binding, CurveSet& r_groom) {
  AttributeSet& prims = r_groom.curve_attributes();
  prims.remove("skinprim");
  prims.remove("skinprimuv");
  prims.add("skinprim", AttrType::Int32, 1)
      .set_values<std::int32_t>(
          std::vector<std::int32_t>(binding.prim.begin(), binding.prim.end()));
  std::vector<float> uv;
  uv.reserve(binding.uv.size() * 2);
  for (const auto& v : binding.uv) {
    uv.push_back(v.x());
    uv.push_back(v.y());
  }
  Attribute& a = prims.add("skinprimuv", AttrType::Float32, 2);
  a.set_qualifier("vector");
  a.set_values(std::move(uv));
}

Vec3f skin_attachment_point(const Mesh& skin, std::span<const Vec3f> pos, const SkinBinding& b,
                            int curve_i) {
  const int prim = b.prim[curve_i];
  const Eigen::Vector2d uv = b.uv[curve_i].cast<double>();
  if (skin.face_corners(prim).size == 4) {
    Vec3d q[4];
    for (int k = 0; k < 4; ++k) q[k] = corner_pos(skin, pos, prim, k);
    return bilinear(q, uv.x(), uv.y()).cast<float>();
  }
  return ((1 - uv.x() - uv.y()) * corner_pos(skin, pos, prim, 0) +
          uv.x() * corner_pos(skin, pos, prim, 1) + uv.y() * corner_pos(skin, pos, prim, 2))
      .cast<float>();
}

SkinFrame skin_attachment_frame(const Mesh& skin, std::span<const Vec3f> pos, const SkinBinding& b,
                                int curve_i) {
  const int prim = b.prim[curve_i];
  const int k = containing_corner(skin.face_corners(prim).size, b.uv[curve_i]);
  const Vec3d p0 = corner_pos(skin, pos, prim, 0), p1 = corner_pos(skin, pos, prim, k),
              p2 = corner_pos(skin, pos, prim, k + 1);
  Vec3d x = (p1 - p0).normalized();
  Vec3d n = (p1 - p0).cross(p2 - p0).normalized();
  if (!x.allFinite() || !n.allFinite()) {  // a collapsed triangle: keep a valid frame
    x = Vec3d::UnitX();
    n = Vec3d::UnitZ();
  }
  SkinFrame f;
  f.origin = skin_attachment_point(skin, pos, b, curve_i);
  f.axes.col(0) = x.cast<float>();
  f.axes.col(1) = n.cast<float>();
  f.axes.col(2) = x.cross(n).cast<float>();
  return f;
}

void skin_attachment_points(const Mesh& skin, std::span<const Vec3f> pos, const SkinBinding& b,
                            std::span<Vec3f> r_targets) {
  parallel_for(static_cast<int>(r_targets.size()), 1024, [&](int begin, int end) {
    for (int c = begin; c < end; ++c) r_targets[c] = skin_attachment_point(skin, pos, b, c);
  });
}

void skin_deform_curves(const CurveSet& groom_rest, const Mesh& skin,
                        std::span<const Vec3f> skin_rest, std::span<const Vec3f> skin_anim,
                        const SkinBinding& b, std::span<const int> curves,
                        std::span<Vec3f> r_positions, std::span<const Vec3f> skin_velocity,
                        std::span<Vec3f> r_velocity) {
  const auto rest = groom_rest.positions();
  const bool moving = !skin_velocity.empty() && !r_velocity.empty();
  parallel_for(static_cast<int>(curves.size()), 256, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const int c = curves[i];
      const SkinFrame from = skin_attachment_frame(skin, skin_rest, b, c);
      const SkinFrame to = skin_attachment_frame(skin, skin_anim, b, c);
      const Eigen::Matrix3f r = to.axes * from.axes.transpose();
      for (const int p : groom_rest.points(c))
        r_positions[p] = to.origin + r * (rest[p] - from.origin);
      if (!moving) continue;
      // The containing triangle's velocity: its vertices' v, the attachment point's v by the
      // same primuv, and the angular velocity minimising sum |w x r_k - (v_k - v_c)|^2.
      const Vec3f v_attach = skin_attachment_point(skin, skin_velocity, b, c);
      const int prim = b.prim[c];
      const int k = containing_corner(skin.face_corners(prim).size, b.uv[c]);
      const int corner[3] = {0, k, k + 1};
      Vec3d centre = Vec3d::Zero(), v_centre = Vec3d::Zero();
      Vec3d x[3], v[3];
      for (int q = 0; q < 3; ++q) {
        const int point = skin.corner_points()[skin.face_offsets()[prim] + corner[q]];
        x[q] = skin_anim[point].cast<double>();
        v[q] = skin_velocity[point].cast<double>();
        centre += x[q] / 3.0;
        v_centre += v[q] / 3.0;
      }
      Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
      Vec3d rhs = Vec3d::Zero();
      for (int q = 0; q < 3; ++q) {
        const Vec3d arm = x[q] - centre;
        a += arm.squaredNorm() * Eigen::Matrix3d::Identity() - arm * arm.transpose();
        rhs += arm.cross(v[q] - v_centre);
      }
      const Vec3d w = std::abs(a.determinant()) > 1e-30 ? Vec3d(a.inverse() * rhs) : Vec3d::Zero();
      for (const int p : groom_rest.points(c)) {
        r_velocity[p] = v_attach + w.cast<float>().cross(r_positions[p] - to.origin);
      }
    }
  });
}

}  // namespace hair
