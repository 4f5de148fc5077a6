/// \file
/// Skin attachment (SPEC §5.1, §7): each curve root bound to the closest point of the rest skin
/// (`prepare`), the animated attachment point per frame, and the rigid transform of the
/// attachment triangle for curves that ride the skin. Binding is once (k-d tree over triangle
/// centroids, exact closest point); per frame costs O(curves), parallel.
#pragma once

#include <span>
#include <vector>

#include "hair/curves.h"
#include "hair/mesh.h"

namespace hair {

/// Per curve: skin polygon and Houdini-style primuv on it (barycentric (u, v) on triangles,
/// P = (1-u-v) P0 + u P1 + v P2; bilinear on quads).
struct SkinBinding {
  std::vector<int> prim;
  std::vector<Eigen::Vector2f> uv;
};

/// Binds every curve root to the closest point of `skin_rest` (ties: lowest polygon number).
/// Throws InputError if the skin has a polygon with more than 4 vertices or no polygons.
SkinBinding bind_roots(const CurveSet& groom_rest, const Mesh& skin_rest);

/// Reads prim `skinprim` / `skinprimuv` from the groom; throws InputError naming the curve when
/// they are malformed or name a polygon the skin does not have. Returns an empty binding when
/// the groom has neither attribute.
SkinBinding read_skin_binding(const CurveSet& groom, const Mesh& skin_rest);
/// Writes prim `skinprim` (int) and `skinprimuv` (2 floats).
void write_skin_binding(const SkinBinding& binding, CurveSet& r_groom);

/// A rigid frame on the skin: origin and orthonormal axes (columns).
struct SkinFrame {
  Vec3f origin;
  Eigen::Matrix3f axes;
};

/// The attachment point of curve `curve_i` on the skin with point positions `skin_positions`.
Vec3f skin_attachment_point(const Mesh& skin, std::span<const Vec3f> skin_positions,
                            const SkinBinding& binding, int curve_i);
/// The attachment frame: origin the attachment point, axes unit(P1 - P0) of the containing
/// triangle, the unit face normal, and their cross product.
SkinFrame skin_attachment_frame(const Mesh& skin, std::span<const Vec3f> skin_positions,
                                const SkinBinding& binding, int curve_i);

/// Per curve animated attachment points (for root attachment), into `r_targets`.
void skin_attachment_points(const Mesh& skin, std::span<const Vec3f> skin_positions,
                            const SkinBinding& binding, std::span<Vec3f> r_targets);

/// Moves the listed curves rigidly with their attachment frames from rest to anim. With
/// `skin_velocity` (per skin point, units/s), the curves' points get the velocity of their
/// triangle moving rigidly: the attachment point's velocity plus the triangle's best-fit angular
/// velocity crossed with the arm (into `r_velocity`, groom-sized).
void skin_deform_curves(const CurveSet& groom_rest, const Mesh& skin,
                        std::span<const Vec3f> skin_rest, std::span<const Vec3f> skin_anim,
                        const SkinBinding& binding, std::span<const int> curves,
                        std::span<Vec3f> r_positions, std::span<const Vec3f> skin_velocity = {},
                        std::span<Vec3f> r_velocity = {});

}  // namespace hair
