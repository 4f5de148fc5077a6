#include "hair/scene/demo_scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace hair::scene {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

/// The head: an ellipsoid, Y up, face towards +Z.
const Vec3f kHeadRadii(8.0f, 10.0f, 9.0f);
const Vec3f kNeckPivot(0.0f, -9.0f, -1.0f);

Vec3f ellipsoid_point(float theta, float phi) {
  // theta: polar angle from +Y, phi: around Y.
  return Vec3f(kHeadRadii.x() * std::sin(theta) * std::sin(phi), kHeadRadii.y() * std::cos(theta),
               kHeadRadii.z() * std::sin(theta) * std::cos(phi));
}

Vec3f ellipsoid_normal(const Vec3f& p) {
  return p.cwiseQuotient(kHeadRadii.cwiseProduct(kHeadRadii)).normalized();
}

/// Pushes p out of the head (scaled by `margin`).
Vec3f outside_head(const Vec3f& p, float margin) {
  const Vec3f q = p.cwiseQuotient(kHeadRadii * margin);
  const float r = q.norm();
  return r < 1.0f ? Vec3f(p / r) : p;
}

Mesh make_head_mesh() {
  const int rings = 24;
  const int segments = 48;
  std::vector<Vec3f> points;
  points.push_back(ellipsoid_point(0.0f, 0.0f));
  for (int i = 1; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      points.push_back(ellipsoid_point(kPi * float(i) / rings, 2.0f * kPi * float(j) / segments));
    }
  }
  points.push_back(ellipsoid_point(kPi, 0.0f));
  const int bottom = static_cast<int>(points.size()) - 1;
  const auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  std::vector<int> offsets{0};
  std::vector<int> corners;
  const auto face = [&](std::initializer_list<int> v) {
    corners.insert(corners.end(), v);
    offsets.push_back(static_cast<int>(corners.size()));
  };
  for (int j = 0; j < segments; ++j) face({0, ring(1, j + 1), ring(1, j)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j)
      face({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)});
  }
  for (int j = 0; j < segments; ++j) face({ring(rings - 1, j), ring(rings - 1, j + 1), bottom});
  return Mesh(std::move(points), std::move(offsets), std::move(corners));
}

/// Rigid head motion at time t (seconds): a turn and a nod about the neck.
Eigen::Affine3f head_motion(double t) {
  const float yaw = 0.55f * static_cast<float>(std::sin(2.0 * std::numbers::pi * t / 2.0));
  const float pitch = 0.25f * static_cast<float>(std::sin(2.0 * std::numbers::pi * t / 1.0 + 1.0));
  const float roll = 0.08f * static_cast<float>(std::sin(2.0 * std::numbers::pi * t / 1.5));
  Eigen::Affine3f m = Eigen::Affine3f::Identity();
  m.translate(kNeckPivot);
  m.rotate(Eigen::AngleAxisf(yaw, Vec3f::UnitY()));
  m.rotate(Eigen::AngleAxisf(pitch, Vec3f::UnitX()));
  m.rotate(Eigen::AngleAxisf(roll, Vec3f::UnitZ()));
  m.translate(-kNeckPivot);
  return m;
}

/// One strand grown from a scalp root: combed down and back under its own weight, with waves or
/// curls around the centre line.
void grow_strand(const Vec3f& root, float length, int n, bool curly, std::mt19937& rng,
                 std::span<Vec3f> r_points) {
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  const Vec3f normal = ellipsoid_normal(root);
  const Vec3f comb = Vec3f(0.15f * root.x() / kHeadRadii.x(), -1.0f, -0.35f).normalized();
  const float phase = 2.0f * kPi * uni(rng);
  // Curls and waves long enough to be resolved by 24-32 points.
  const float amplitude = curly ? 0.3f + 0.3f * uni(rng) : 0.1f + 0.25f * uni(rng);
  const float period = curly ? 3.0f + 2.0f * uni(rng) : 6.0f + 6.0f * uni(rng);
  const float stiffness = 0.25f + 0.3f * uni(rng);
  // Centre line by marching.
  std::vector<Vec3f> centre(n);
  centre[0] = root;
  const float step = length / float(n - 1);
  Vec3f dir = normal;
  for (int j = 1; j < n; ++j) {
    const float s = step * float(j);
    const float a = std::min(1.0f, s / (length * stiffness + 2.0f));
    dir = (normal * (1.0f - a) + comb * a).normalized();
    centre[j] = outside_head(centre[j - 1] + dir * step, 1.03f);
  }
  // Waves or a helix about the centre line, growing from zero at the root.
  Vec3f side = normal.cross(Vec3f::UnitY());
  if (side.norm() < 1e-3f) side = Vec3f::UnitX();
  side.normalize();
  for (int j = 0; j < n; ++j) {
    const Vec3f t = j + 1 < n ? Vec3f(centre[j + 1] - centre[j]) : Vec3f(centre[j] - centre[j - 1]);
    const Vec3f tn = t.normalized();
    const Vec3f b1 = (side - tn * tn.dot(side)).normalized();
    const Vec3f b2 = tn.cross(b1);
    const float s = step * float(j);
    const float ramp = std::min(1.0f, s / 2.0f);
    const float angle = 2.0f * kPi * s / period + phase;
    const Vec3f offset = curly ? Vec3f(amplitude * (b1 * std::cos(angle) + b2 * std::sin(angle)))
                               : Vec3f(amplitude * b1 * std::sin(angle));
    r_points[j] = j == 0 ? root : outside_head(centre[j] + offset * ramp, 1.02f);
  }
}

/// Follow-the-leader guide simulation with shape matching to the moving rest style.
class GuideSim {
 public:
  GuideSim(const CurveSet& rest)
      : rest_(rest), x_(rest.positions().begin(), rest.positions().end()), prev_(x_) {
    const auto p = rest.positions();
    lengths_.resize(p.size(), 0.0f);
    for (int g = 0; g < rest.curves_num(); ++g) {
      for (const int i : rest.points(g)) {
        if (i > rest.points(g).first()) lengths_[i] = (p[i] - p[i - 1]).norm();
      }
    }
  }

  void step(const Eigen::Affine3f& head, float dt) {
    const Vec3f gravity(0.0f, -980.0f * 0.02f, 0.0f);  // scaled: a light, springy groom
    const auto rest = rest_.positions();
    for (int g = 0; g < rest_.curves_num(); ++g) {
      const IndexRange pts = rest_.points(g);
      for (int j = 0; j < pts.size; ++j) {
        const int i = pts.start + j;
        const Vec3f target = head * rest[i];
        if (j < 2) {
          prev_[i] = x_[i];
          x_[i] = target;
          continue;
        }
        const Vec3f velocity = (x_[i] - prev_[i]) * 0.85f;
        prev_[i] = x_[i];
        Vec3f next = x_[i] + velocity + gravity * dt * dt;
        const float u = float(j) / float(pts.size - 1);
        const float k = 0.1f * (1.0f - u) + 0.06f;
        next += k * (target - next);
        x_[i] = next;
      }
      for (int j = 1; j < pts.size; ++j) {
        const int i = pts.start + j;
        const Vec3f d = x_[i] - x_[i - 1];
        const float len = d.norm();
        Vec3f fixed = len > 0 ? Vec3f(x_[i - 1] + d * (lengths_[i] / len)) : x_[i];
        // Keep out of the (moving) head.
        const Vec3f local = head.inverse() * fixed;
        fixed = head * outside_head(local, 1.01f);
        x_[i] = fixed;
      }
    }
  }

  const std::vector<Vec3f>& positions() const { return x_; }

 private:
  const CurveSet& rest_;
  std::vector<Vec3f> x_;
  std::vector<Vec3f> prev_;
  std::vector<float> lengths_;
};

}  // namespace

DemoScene make_demo_scene(const DemoSceneOptions& o) {
  DemoScene scene;
  scene.fps = o.fps;
  scene.skin_rest = make_head_mesh();
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);

  // Roots on the scalp: the top and back of the head, not the face or below the ears.
  std::vector<Vec3f> roots;
  roots.reserve(o.curves);
  while (static_cast<int>(roots.size()) < o.curves) {
    const float y = 2.0f * uni(rng) - 1.0f;
    const float phi = 2.0f * kPi * uni(rng);
    const float theta = std::acos(y);
    const Vec3f p = ellipsoid_point(theta, phi);
    const bool face = p.z() > 3.0f && p.y() < 5.5f;
    if (p.y() < -2.5f || face) continue;
    roots.push_back(p);
  }
  std::vector<int> counts(o.curves);
  std::uniform_int_distribution<int> points(o.min_points, o.max_points);
  for (int& c : counts) c = points(rng);
  scene.groom = CurveSet(counts);
  auto positions = scene.groom.positions_for_write();
  std::vector<float> widths(scene.groom.points_num());
  for (int c = 0; c < o.curves; ++c) {
    const bool short_hair = uni(rng) < 0.08f;
    const bool curly = uni(rng) < 0.3f;
    const float length = short_hair ? 2.0f + 3.0f * uni(rng) : 10.0f + 12.0f * uni(rng);
    const IndexRange pts = scene.groom.points(c);
    grow_strand(roots[c], length, pts.size, curly, rng, positions.subspan(pts.start, pts.size));
    for (int j = 0; j < pts.size; ++j)
      widths[pts.start + j] = 0.02f * (1.0f - 0.8f * float(j) / float(pts.size - 1));
  }
  scene.groom.point_attributes().add("width", AttrType::Float32, 1).set_values(std::move(widths));

  // Guides: a spread-out subset (greedy dart throwing on the roots), some cut short.
  std::vector<int> order(o.curves);
  for (int i = 0; i < o.curves; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  const float area = 4.0f * kPi * 9.0f * 9.0f * 0.6f;
  float spacing = std::sqrt(area / float(std::max(1, o.guides))) * 0.9f;
  std::vector<int> chosen;
  while (static_cast<int>(chosen.size()) < o.guides && spacing > 1e-3f) {
    for (const int c : order) {
      if (static_cast<int>(chosen.size()) >= o.guides) break;
      if (std::find(chosen.begin(), chosen.end(), c) != chosen.end()) continue;
      const IndexRange pts = scene.groom.points(c);
      if (pts.size < 8) continue;
      bool far = true;
      for (const int other : chosen) {
        if ((roots[other] - roots[c]).squaredNorm() < spacing * spacing) {
          far = false;
          break;
        }
      }
      if (far) chosen.push_back(c);
    }
    spacing *= 0.8f;
  }
  std::sort(chosen.begin(), chosen.end());
  scene.guide_sources = chosen;
  std::vector<int> guide_counts;
  for (const int c : chosen) {
    int n = scene.groom.points(c).size;
    if (uni(rng) < o.short_guide_fraction)
      n = std::max(6, static_cast<int>(float(n) * (0.7f + 0.2f * uni(rng))));
    guide_counts.push_back(n);
  }
  scene.guides_rest = CurveSet(guide_counts);
  auto guide_positions = scene.guides_rest.positions_for_write();
  for (std::size_t g = 0; g < chosen.size(); ++g) {
    const IndexRange src = scene.groom.points(chosen[g]);
    const IndexRange dst = scene.guides_rest.points(static_cast<int>(g));
    std::copy_n(positions.begin() + src.start, dst.size, guide_positions.begin() + dst.start);
  }

  // Animation: simulate with substeps, sample frames 0..frames+1, difference for v and accel.
  const double h = 1.0 / o.fps;
  const int substeps = 8;
  GuideSim sim(scene.guides_rest);
  std::vector<std::vector<Vec3f>> samples;
  for (int warm = 0; warm < 24 * substeps; ++warm) sim.step(head_motion(0.0), float(h / substeps));
  for (int frame = 0; frame <= o.frames + 1; ++frame) {
    if (frame > 0) {
      for (int k = 1; k <= substeps; ++k) {
        sim.step(head_motion((frame - 1 + double(k) / substeps) * h), float(h / substeps));
      }
    }
    samples.push_back(sim.positions());
  }
  for (int frame = 1; frame <= o.frames; ++frame) {
    CurveSet anim = scene.guides_rest;
    std::copy(samples[frame].begin(), samples[frame].end(), anim.positions_for_write().begin());
    std::vector<float> v(3 * samples[frame].size()), a(3 * samples[frame].size());
    for (std::size_t i = 0; i < samples[frame].size(); ++i) {
      const Vec3f vel = (samples[frame + 1][i] - samples[frame - 1][i]) / float(2.0 * h);
      const Vec3f acc =
          (samples[frame + 1][i] - 2.0f * samples[frame][i] + samples[frame - 1][i]) / float(h * h);
      for (int c = 0; c < 3; ++c) {
        v[3 * i + c] = vel[c];
        a[3 * i + c] = acc[c];
      }
    }
    Attribute& va = anim.point_attributes().add("v", AttrType::Float32, 3);
    va.set_qualifier("vector");
    va.set_values(std::move(v));
    Attribute& aa = anim.point_attributes().add("accel", AttrType::Float32, 3);
    aa.set_qualifier("vector");
    aa.set_values(std::move(a));
    scene.guides_anim.push_back(std::move(anim));
    const Eigen::Affine3f head = head_motion(frame * h);
    std::vector<Vec3f> skin(scene.skin_rest.positions().begin(), scene.skin_rest.positions().end());
    for (Vec3f& p : skin) p = head * p;
    scene.skin_anim.push_back(std::move(skin));
  }
  return scene;
}

}  // namespace hair::scene
