#include "hair/deform.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <utility>

#include <Eigen/Geometry>

#include <tbb/task_arena.h>

#include "blend.h"
#include "line_storage.h"
#include "parallel.h"

namespace hair {
namespace {

/// Reads one guide along a curve whose parameters only grow: the segment is found by walking.
class GuideWalker {
 public:
  GuideWalker(const GuideRest& rest, const GuideState& state, int g)
      : rest_(rest), state_(state), g_(g), a_(rest.offsets[g]), last_(rest.offsets[g + 1] - 1) {}

  /// Moves to the segment holding u (u < 1) and returns the fraction along it.
  float seek(float u) {
    while (a_ + 1 < last_ && u >= rest_.u[a_ + 1]) ++a_;
    return std::clamp((u - rest_.u[a_]) * rest_.inv_du[a_], 0.0f, 1.0f);
  }

  /// Position at u (w holds no meaning: callers use the first three components).
  Eigen::Vector4f position(float u) {
    if (u >= 1.0f || a_ >= last_) {
      if (u <= 1.0f) return state_.points4[last_];
      Vec3f pos, tan;
      extension_point(state_, g_, (u - 1.0f) * state_.extensions[g_].length, pos, tan);
      return Eigen::Vector4f(pos.x(), pos.y(), pos.z(), 0.0f);
    }
    const float f = seek(u);
    const Eigen::Vector4f& p0 = state_.points4[a_];
    return p0 + f * (state_.points4[a_ + 1] - p0);
  }

  /// Position, rotation (as xyzw coefficients), tangent (when kTangent) and twist at u.
  template <bool kTangent = true>
  void read(float u, Eigen::Vector4f& r_pos, Eigen::Vector4f& r_rot, Eigen::Vector4f& r_tan,
            float& r_twist) {
    if (u >= 1.0f || a_ >= last_) {
      tip_ = true;
      r_rot = state_.rotations[last_].coeffs();
      r_twist = state_.twist.empty() ? 0.0f : state_.twist[last_];
      if (u > 1.0f) {
        Vec3f pos, tan;
        extension_point(state_, g_, (u - 1.0f) * state_.extensions[g_].length, pos, tan);
        r_pos = Eigen::Vector4f(pos.x(), pos.y(), pos.z(), 0.0f);
        r_tan = Eigen::Vector4f(tan.x(), tan.y(), tan.z(), 0.0f);
      } else {
        r_pos = state_.points4[last_];
        r_tan = tangent4(last_);
      }
      return;
    }
    const float f = seek(u);
    tip_ = false;
    f_ = f;
    r_pos = state_.points4[a_] + f * (state_.points4[a_ + 1] - state_.points4[a_]);
    // The guide's unit tangent at u (SPEC §3: T_B blends unit tangents).
    if constexpr (kTangent)
      r_tan = (tangent4(a_) + f * (tangent4(a_ + 1) - tangent4(a_))).normalized();
    const Eigen::Vector4f q0 = state_.rotations[a_].coeffs();
    r_rot = q0 + f * (state_.rotations[a_ + 1].coeffs() - q0);
    // nlerp: |q|^2 = 1 - x with x = 2 f (1 - f) (1 - q0.q1) for unit q0, q1. For the small
    // rotations between neighbouring guide points 1 / sqrt(1 - x) is 1 + x/2 + 3x^2/8 to float
    // precision (error 5x^3/16 < 4e-8 for x < 0.005); larger steps take the square root.
    const float x = 2.0f * f * (1.0f - f) * (1.0f - state_.rotation_dots[a_]);
    r_rot *= x < 0.005f ? 1.0f + x * (0.5f + 0.375f * x) : 1.0f / std::sqrt(1.0f - x);
    r_twist = state_.twist.empty()
                  ? 0.0f
                  : state_.twist[a_] + f * (state_.twist[a_ + 1] - state_.twist[a_]);
  }

  /// Packed motion (GuideMotion::packed) at the parameter of the last read(), whose position
  /// was `pos`: interpolated between points, or past the tip carried rigidly from the tip (SPEC
  /// §3).
  void motion(const GuideMotion& m, const Vec3f& pos,
              std::array<Eigen::Vector4f, 3>& r_packed) const {
    if (tip_) {
      const Vec3f& w = m.angular_velocity[last_];
      const Vec3f& alpha = m.angular_acceleration[last_];
      const Vec3f d = pos - state_.positions[last_];
      r_packed =
          pack_motion(m.velocity[last_] + w.cross(d),
                      m.acceleration[last_] + alpha.cross(d) + w.cross(w.cross(d)), w, alpha);
      return;
    }
    const auto& a = m.packed[a_];
    const auto& b = m.packed[a_ + 1];
    for (int k = 0; k < 3; ++k) r_packed[k] = a[k] + f_ * (b[k] - a[k]);
  }

  Eigen::Vector4f tangent4(int k) const {
    const Vec3f& t = state_.tangents[k];
    return Eigen::Vector4f(t.x(), t.y(), t.z(), 0.0f);
  }

  /// Twist attribute at the tip.
  float tip_twist() const { return state_.twist.empty() ? 0.0f : state_.twist[last_]; }

 private:
  const GuideRest& rest_;
  const GuideState& state_;
  int g_;
  int a_;
  int last_;
  float f_ = 0.0f;
  bool tip_ = false;
};

/// Per-thread buffers, grown to the longest curve once and then reused.
struct Scratch {
  std::vector<Vec3f> blend;
  std::vector<Eigen::Vector4f> rotation;
  std::vector<Eigen::Vector4f> reference;
  std::vector<Vec3f> tangent;
  std::vector<float> twist;
  std::vector<Vec3f> before;
  /// Whether `tangent` was filled by the last blend.
  bool has_tangent = false;
  std::vector<Vec3f> velocity;
  std::vector<Vec3f> acceleration;
  std::vector<Vec3f> angular_velocity;
  std::vector<Vec3f> angular_acceleration;
  /// The blend kernel's sums (blend::workspace_floats), rows on cache lines.
  LineVector<float> work;
  /// The displaced points as the follow-the-leader chain reads them (blend::chain_stage_floats).
  LineVector<float> stage;
  /// A curve's points (the chain's, or the displaced ones), finished here (tightening, motion)
  /// and then streamed to the output.
  LineVector<Vec3f> placed;
  /// The kernel transport's v and accel, streamed to the output.
  LineVector<Vec3f> placed_velocity;
  LineVector<Vec3f> placed_acceleration;

  void reserve(int n) {
    if (static_cast<int>(blend.size()) >= n) return;
    work.resize(blend::workspace_floats(n));
    stage.resize(blend::chain_stage_floats(n));
    placed.resize(n);
    placed_velocity.resize(n);
    placed_acceleration.resize(n);
    velocity.resize(n);
    acceleration.resize(n);
    angular_velocity.resize(n);
    angular_acceleration.resize(n);
    blend.resize(n);
    rotation.resize(n);
    reference.resize(n);
    tangent.resize(n);
    twist.resize(n);
    before.resize(n);
  }
};

Scratch& thread_scratch() {
  thread_local Scratch scratch;
  return scratch;
}

/// Curves deformed together (see the batch loop in deform_groom).
constexpr int kBatch = blend::kChainLanes;
/// How many curves ahead the guides a curve reads are prefetched.
constexpr int kPrefetchAhead = 8;
/// Curves ahead of the one being deformed whose segments and offsets are asked for a second time.
constexpr int kPrefetchSoon = 2;
using Lanes = std::array<Scratch, kBatch>;

/// Blends the curve's guides at its points into the scratch buffers. Point-major: every guide
/// of the curve is walked in step, so the sums stay in registers.
void blend_curve(const Capture& capture, const Binding& binding, const GuideRest& guides,
                 const GuideState& state, const Params& params, int curve_i, IndexRange pts,
                 Scratch& s, bool want_frames, const GuideMotion* motion = nullptr) {
  constexpr int kMaxWalkers = 32;
  const int n = pts.size;
  const auto ids = capture.guides_of(curve_i);
  const auto weights = capture.weights_of(curve_i);
  const int k = static_cast<int>(ids.size());
  HAIR_CHECK_LE(k, kMaxWalkers);
  const float curve_length = binding.curve_length[curve_i];
  const float* arc = binding.arc_lengths(curve_i);
  alignas(16) float inv_length[kMaxWalkers];
  // Walkers are constructed in place (no default constructor).
  alignas(GuideWalker) unsigned char storage[kMaxWalkers * sizeof(GuideWalker)];
  GuideWalker* walkers = reinterpret_cast<GuideWalker*>(storage);
  for (int i = 0; i < k; ++i) {
    new (&walkers[i]) GuideWalker(guides, state, ids[i]);
    inv_length[i] = 1.0f / guides.length[ids[i]];
  }
  if (!want_frames) {
    for (int j = 0; j < n; ++j) {
      Eigen::Vector4f sum = Eigen::Vector4f::Zero();
      for (int i = 0; i < k; ++i) sum += weights[i] * walkers[i].position(arc[j] * inv_length[i]);
      s.blend[j] = sum.head<3>();
    }
    return;
  }
  const bool has_twist = !state.twist.empty();
  // The blended tangent is the twist axis; without any twist it is not read (the rare
  // length-preservation fallback that needs it samples it on its own).
  const bool want_tangent = has_twist || (params.use_twist && params.twist != 0.0);
  s.has_tangent = want_tangent;
  for (int j = 0; j < n; ++j) {
    Eigen::Vector4f sum = Eigen::Vector4f::Zero();
    Eigen::Vector4f tangent = Eigen::Vector4f::Zero();
    Eigen::Vector4f rotation = Eigen::Vector4f::Zero();
    Eigen::Vector4f reference = Eigen::Vector4f::Zero();
    float twist = 0.0f;
    std::array<Eigen::Vector4f, 3> moving{Eigen::Vector4f::Zero(), Eigen::Vector4f::Zero(),
                                          Eigen::Vector4f::Zero()};
    for (int i = 0; i < k; ++i) {
      const float w = weights[i];
      const float u = arc[j] * inv_length[i];
      Eigen::Vector4f pos, tan;
      Eigen::Vector4f rot;
      float tw = 0.0f;
      if (want_tangent) {
        walkers[i].read<true>(u, pos, rot, tan, tw);
      } else {
        walkers[i].read<false>(u, pos, rot, tan, tw);
      }
      sum += w * pos;
      // Sign-align every rotation with the highest-weight guide's.
      if (i == 0) {
        reference = rot;
      } else if (rot.dot(reference) < 0.0f) {
        rot = -rot;
      }
      rotation += w * rot;
      if (want_tangent) tangent += w * tan;
      if (motion != nullptr) {
        std::array<Eigen::Vector4f, 3> packed;
        walkers[i].motion(*motion, pos.head<3>(), packed);
        for (int c = 0; c < 3; ++c) moving[c] += w * packed[c];
      }
      if (has_twist) {
        // The twist attribute past the tip follows twist_extension (SPEC §5).
        float value = tw;
        const int g = ids[i];
        if (params.twist_extension == TwistExtension::Normalize) {
          const float sample_u = arc[j] / std::max(curve_length, guides.length[g]);
          value = sample_guide(guides, state, g, sample_u).twist;
        } else if (u > 1.0f) {
          value = params.twist_extension == TwistExtension::Extrapolate ? walkers[i].tip_twist() * u
                                                                        : walkers[i].tip_twist();
        }
        twist += w * value;
      }
    }
    s.blend[j] = sum.head<3>();
    s.rotation[j] = rotation;
    s.tangent[j] = tangent.head<3>();
    s.twist[j] = twist;
    if (motion != nullptr) {
      unpack_motion(moving, s.velocity[j], s.acceleration[j], s.angular_velocity[j],
                    s.angular_acceleration[j]);
    }
  }
}

/// The buffers a blend::Guides view points into besides the guide state itself.
struct KernelGuideBuffers {
  std::vector<blend::Extension> extensions;
  /// 1 / rest length per guide (blend::Guides::inv_length).
  std::vector<float> inv_length;
  /// blend::Guides::columns and column_offsets, filled only for a kernel that reads them
  /// (every row on a cache line).
  LineVector<float> columns;
  std::vector<int> column_offsets;
  /// blend::Guides::segment_records and motion_records, filled only for a kernel that reads them.
  LineVector<float> segment_records;
  LineVector<float> motion_records;
  /// blend::Guides::rotation_sign.
  std::vector<float> rotation_sign;
};

/// blend::Guides::rotation_sign: each guide's sign against the frame's common rotation m (the
/// sum of the guides' root rotations, each signed towards the first's), when all its rotations,
/// so signed, lie within acos(0.75) = 41.4 degrees of m (a rotation angle of 82.8 degrees); else
/// 0. Two interpolated rotations of such guides (chords between their points, so as close to m)
/// are then less than 82.8 degrees apart and their dot product has the sign of the product of
/// the guides' signs, by a margin (at least 0.125 of their lengths, each at least 0.75) far above
/// the rounding of the kernel's dot product: the kernel's sign alignment is known per guide.
void fill_rotation_signs(const GuideRest& guides, const GuideState& state,
                         std::vector<float>& r_sign) {
  const int guides_num = guides.guides_num();
  r_sign.assign(guides_num, 0.0f);
  if (state.rotations.empty()) return;
  const auto rotation = [&](int k) { return state.rotations[k].coeffs(); };
  // (Every guide's points start at its offset; the first point of all is a root.)
  const Eigen::Vector4f first = rotation(0);
  Eigen::Vector4f m = Eigen::Vector4f::Zero();
  for (int g = 0; g < guides_num; ++g) {
    if (guides.offsets[g + 1] == guides.offsets[g]) continue;
    const Eigen::Vector4f root = rotation(guides.offsets[g]);
    m += root.dot(first) < 0.0f ? -root : root;
  }
  const float norm = m.norm();
  if (!(norm > 0.0f)) return;
  m /= norm;
  // (Rounding here only moves the cap's edge by about 1e-7; the margin the kernel needs is 0.07.)
  constexpr float kCap = 0.75f;
  for (int g = 0; g < guides_num; ++g) {
    const int begin = guides.offsets[g], end = guides.offsets[g + 1];
    if (begin == end) continue;
    const float sign = rotation(begin).dot(m) < 0.0f ? -1.0f : 1.0f;
    bool inside = true;
    for (int k = begin; k < end && inside; ++k) inside = sign * rotation(k).dot(m) >= kCap;
    if (inside) r_sign[g] = sign;
  }
}

/// The guide points as blend::Guides::segment_records and, with motion, the guides' motion as
/// motion_records, in one pass over the guide points: each value by the same float operations
/// the kernel makes on the points, rotations and packed motion without them, so the same bits
/// either way.
void fill_records(const GuideRest& guides, const GuideState& state, const GuideMotion* motion,
                  KernelGuideBuffers& r_buffers) {
  constexpr int kFloats = blend::kSegmentRecordFloats;
  constexpr int kMotionFloats = blend::kMotionRecordFloats;
  const std::size_t points_num = state.points4.size();
  r_buffers.segment_records.resize(kFloats * points_num);
  r_buffers.motion_records.resize(motion != nullptr ? kMotionFloats * points_num : 0);
  float* records = r_buffers.segment_records.data();
  float* motion_records = r_buffers.motion_records.data();
  parallel_for(guides.guides_num(), 16, [&](int begin, int end) {
    for (int g = begin; g < end; ++g) {
      const IndexRange pts = guides.points(g);
      for (int j = 0; j < pts.size; ++j) {
        const int i = pts.start + j;
        const int next = j + 1 < pts.size ? i + 1 : i;
        const Eigen::Vector4f& p = state.points4[i];
        const Eigen::Vector4f& qa = state.rotations[i].coeffs();
        const Eigen::Vector4f& qb = state.rotations[next].coeffs();
        float* r = records + kFloats * std::size_t(i);
        const float ends =
            std::fma(qa[3], qb[3], std::fma(qa[2], qb[2], std::fma(qa[1], qb[1], qa[0] * qb[0])));
        for (int k = 0; k < 3; ++k) {
          r[k] = p[k];
          r[8 + k] = next != i ? state.points4[next][k] - p[k] : 0.0f;
        }
        r[3] = 2.0f * (1.0f - ends);
        r[11] = 0.0f;
        for (int k = 0; k < 4; ++k) {
          r[4 + k] = qa[k];
          r[12 + k] = qb[k] - qa[k];
        }
        if (motion == nullptr) continue;
        const float* m = reinterpret_cast<const float*>(&motion->packed[i]);
        const float* m_next = reinterpret_cast<const float*>(&motion->packed[next]);
        float* mr = motion_records + kMotionFloats * std::size_t(i);
        for (int k = 0; k < 12; ++k) {
          // m[0..7], d[0..7], m[8..11], d[8..11]
          mr[k < 8 ? k : k + 8] = m[k];
          mr[k < 8 ? k + 8 : k + 12] = next != i ? m_next[k] - m[k] : 0.0f;
        }
      }
    }
  });
}

/// The guide points as blend::Guides::columns: per guide its rows, one per blend::Column and,
/// with motion, one per float of the motion records.
void fill_guide_columns(const GuideRest& guides, const GuideState& state, const GuideMotion* motion,
                        KernelGuideBuffers& r_buffers) {
  const int guides_num = guides.guides_num();
  const int rows = blend::kColumns + (motion != nullptr ? blend::kMotionColumns : 0);
  // (resize keeps the capacity: no allocation after the first frame.)
  r_buffers.column_offsets.resize(guides_num + 1);
  // Rows padded to whole vectors: each guide's block, and each of its rows, starts on a line.
  int offset = 0;
  for (int g = 0; g < guides_num; ++g) {
    r_buffers.column_offsets[g] = offset;
    offset += rows * blend::padded_points(guides.points(g).size);
  }
  r_buffers.column_offsets[guides_num] = offset;
  const std::size_t floats = offset;
  r_buffers.columns.resize(floats + blend::kColumnPadding);
  std::fill_n(r_buffers.columns.data() + floats, blend::kColumnPadding, 0.0f);
  float* columns = r_buffers.columns.data();
  parallel_for(guides_num, 16, [&](int begin, int end) {
    for (int g = begin; g < end; ++g) {
      const IndexRange pts = guides.points(g);
      const int n = pts.size;
      const int row = blend::padded_points(n);
      float* block = columns + r_buffers.column_offsets[g];
      for (int j = 0; j < n; ++j) {
        const int i = pts.start + j;
        const Eigen::Vector4f& p = state.points4[i];
        const Eigen::Vector4f& q = state.rotations[i].coeffs();
        for (int k = 0; k < 4; ++k) {
          block[(blend::kColumnX + k) * row + j] = p[k];
          block[(blend::kColumnQx + k) * row + j] = q[k];
        }
        block[blend::kColumnInvDu * row + j] = guides.inv_du[i];
        if (motion != nullptr) {
          const float* record = reinterpret_cast<const float*>(&motion->packed[i]);
          for (int k = 0; k < blend::kMotionColumns; ++k)
            block[(blend::kColumns + k) * row + j] = record[k];
        }
      }
    }
  });
}

/// The blend kernel's view of the guides in `state` (and their motion).
blend::Guides kernel_guides(const GuideRest& guides, const GuideState& state,
                            const GuideMotion* motion, KernelGuideBuffers& r_buffers) {
  std::vector<blend::Extension>& r_extensions = r_buffers.extensions;
  HAIR_CHECK_EQ(state.points4.size(), guides.u.size());
  HAIR_CHECK_EQ(state.rotations.size(), guides.u.size());
  HAIR_CHECK_EQ(static_cast<int>(guides.segment_table_offsets.size()), guides.guides_num() + 1);
  static_assert(sizeof(Eigen::Vector4f) == 4 * sizeof(float) && sizeof(Quatf) == 4 * sizeof(float));
  static_assert(sizeof(GuideMotion::packed[0]) == 12 * sizeof(float));
  static_assert(sizeof(GuideMotion::tip_linear[0]) == 48 * sizeof(float));
  blend::Guides g;
  g.points = reinterpret_cast<const float*>(state.points4.data());
  g.rotations = state.rotations.data()->coeffs().data();
  g.inv_du = guides.inv_du.data();
  if (motion != nullptr) {
    HAIR_CHECK_EQ(motion->packed.size(), guides.u.size());
    g.motion = reinterpret_cast<const float*>(motion->packed.data());
    g.tip_linear = reinterpret_cast<const float*>(motion->tip_linear.data());
  }
  g.offsets = guides.offsets.data();
  g.u = guides.u.data();
  g.lut = guides.segment_table.data();
  g.lut_next = guides.segment_next.data();
  g.lut_offsets = guides.segment_table_offsets.data();
  g.walk = guides.segment_walk.data();
  g.length = guides.length.data();
  // Once per guide here, not once per block of points in the kernel.
  r_buffers.inv_length.resize(guides.length.size());
  for (std::size_t i = 0; i < guides.length.size(); ++i)
    r_buffers.inv_length[i] = 1.0f / guides.length[i];
  g.inv_length = r_buffers.inv_length.data();
  r_extensions.resize(state.extensions.size());
  for (std::size_t i = 0; i < state.extensions.size(); ++i) {
    const GuideExtension& e = state.extensions[i];
    blend::Extension& r = r_extensions[i];
    for (int k = 0; k < 3; ++k) {
      r.tip[k] = e.tip[k];
      r.b[k] = e.b[k];
      r.c[k] = e.c[k];
    }
    r.length = e.length;
    r.step = e.step;
    r.inv_step = e.step > 0.0f ? 1.0f / e.step : 0.0f;
    r.table_offset = e.table_offset;
    r.table_size = e.table_size;
  }
  g.extensions = r_extensions.data();
  static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float));
  g.sigma_table = reinterpret_cast<const float*>(state.sigma_table.data());
  if (blend::kernel().reads_segment_records) {
    fill_records(guides, state, motion, r_buffers);
    g.segment_records = r_buffers.segment_records.data();
    if (motion != nullptr) g.motion_records = r_buffers.motion_records.data();
    fill_rotation_signs(guides, state, r_buffers.rotation_sign);
    g.rotation_sign = r_buffers.rotation_sign.data();
  }
  if (blend::kernel().reads_columns) {
    fill_guide_columns(guides, state, motion, r_buffers);
    g.columns = r_buffers.columns.data();
    g.column_offsets = r_buffers.column_offsets.data();
    g.motion_columns = motion != nullptr;
  }
  return g;
}

/// The kernel's view of the visited curve v; its offsets, out and blend as given.
blend::Curve kernel_curve(const Binding& binding, const Binding::Visit& v, const Vec3f* offset,
                          Vec3f* out, Vec3f* blend) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  blend::Curve k;
  k.arc = binding.arc_length.data() + v.first;
  k.offset = reinterpret_cast<const float*>(offset);
  k.n = v.points;
  k.ids = binding.guide_ids.data() + v.guides_first;
  k.weights = binding.guide_weights.data() + v.guides_first;
  k.k = v.guides;
  k.out = reinterpret_cast<float*>(out);
  k.blend = reinterpret_cast<float*>(blend);
  if (!binding.segments.empty()) {
    k.segments = binding.segments.data() + v.segments_first;
    k.fractions = binding.fractions.data() + v.segments_first;
  }
  return k;
}

/// Asks for the cache lines of [begin, end) ahead of their use.
void prefetch_lines(const void* begin, const void* end) {
  const char* p = static_cast<const char*>(begin);
  const char* e = static_cast<const char*>(end);
  for (; p < e; p += 64) __builtin_prefetch(p, 0, 3);
  if (e > begin) __builtin_prefetch(e - 1, 0, 3);
}

/// Asks for the first and last line of n points to be written: the partial lines of a range
/// blend::stream_floats writes.
void prefetch_line_ends(const Vec3f* points, int n) {
  if (n <= 0) return;
  __builtin_prefetch(points, 1, 3);
  __builtin_prefetch(reinterpret_cast<const char*>(points + n) - 1, 1, 3);
}

/// Starts loading what the kernel will read of the visited curve's guides. Even in visit order
/// the guides change from one curve to the next, and the guide state is larger than the first
/// level cache; without this the kernel waits on one cache miss after another.
void prefetch_guides(const Binding& binding, const Binding::Visit& v, const GuideRest& guides,
                     const blend::Guides& k, bool rotation) {
  for (int i = 0; i < v.guides; ++i) {
    const int g = binding.guide_ids[v.guides_first + i];
    const int begin = guides.offsets[g];
    const int end = guides.offsets[g + 1];
    if (k.columns != nullptr) {
      // The rows it reads windows of, and the tip's record.
      const int row = blend::padded_points(end - begin);
      const int rows = k.motion_columns ? blend::kColumns + blend::kMotionColumns
                       : rotation       ? blend::kColumns
                                        : blend::kColumnQx;
      const float* block = k.columns + k.column_offsets[g];
      prefetch_lines(block, block + rows * row);
      prefetch_lines(k.points + 4 * (end - 1), k.points + 4 * end);
      if (rotation) prefetch_lines(k.rotations + 4 * (end - 1), k.rotations + 4 * end);
    } else if (k.segment_records != nullptr) {
      // The segment records (a line per point), and the tip's record.
      prefetch_lines(k.segment_records + blend::kSegmentRecordFloats * begin,
                     k.segment_records + blend::kSegmentRecordFloats * end);
      prefetch_lines(k.points + 4 * (end - 1), k.points + 4 * end);
      if (rotation) prefetch_lines(k.rotations + 4 * (end - 1), k.rotations + 4 * end);
    } else {
      prefetch_lines(k.points + 4 * begin, k.points + 4 * end);
      if (rotation) prefetch_lines(k.rotations + 4 * begin, k.rotations + 4 * end);
    }
    if (k.motion_records != nullptr) {
      prefetch_lines(k.motion_records + blend::kMotionRecordFloats * begin,
                     k.motion_records + blend::kMotionRecordFloats * end);
    } else if (k.motion != nullptr && !k.motion_columns) {
      prefetch_lines(k.motion + 12 * begin, k.motion + 12 * end);
    }
    if (binding.segments.empty()) {
      prefetch_lines(k.lut + k.lut_offsets[g], k.lut + k.lut_offsets[g + 1]);
      prefetch_lines(k.lut_next + k.lut_offsets[g], k.lut_next + k.lut_offsets[g + 1]);
    }
  }
  if (!binding.segments.empty()) {
    const std::size_t entries = std::size_t(v.guides) * blend::padded_points(v.points);
    const std::uint8_t* segments = binding.segments.data() + v.segments_first;
    prefetch_lines(segments, segments + entries);
    const float* fractions = binding.fractions.data() + v.segments_first;
    prefetch_lines(fractions, fractions + entries);
  }
}

/// T_B at one point, sampled on its own (for the rare fallback of length preservation).
Vec3f blended_tangent(const Capture& capture, const Binding& binding, const GuideRest& guides,
                      const GuideState& state, int curve_i, int j) {
  Vec3f t = Vec3f::Zero();
  const auto ids = capture.guides_of(curve_i);
  const auto weights = capture.weights_of(curve_i);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    t += weights[i] * sample_guide(guides, state, ids[i],
                                   binding.arc_lengths(curve_i)[j] / guides.length[ids[i]])
                          .tangent;
  }
  return t;
}

/// Rotates v right-handedly about the unit axis by angle.
Vec3f rotate_about(const Vec3f& v, const Vec3f& axis, float angle) {
  const float c = std::cos(angle);
  const float sn = std::sin(angle);
  return v * c + axis.cross(v) * sn + axis * (axis.dot(v) * (1.0f - c));
}

/// Moves a curve's points with the blend of blend_curve: offset rotated by the blended rotation
/// (swing), then about the blended tangent by the twist.
void displace_twisted(const Binding& binding, const Params& params, bool swing, int c,
                      IndexRange pts, const Scratch& s, Vec3f* out) {
  const int n = pts.size;
  const float blended_length = binding.blended_length[c];
  const float curve_length = binding.curve_length[c];
  for (int j = 0; j < n; ++j) {
    const Vec3f& o = binding.offsets(c)[j];
    if (!swing) {
      out[j] = s.blend[j] + o;
      continue;
    }
    const Quatf q(Eigen::Vector4f(s.rotation[j] * (1.0f / s.rotation[j].norm())));
    Vec3f v = q * o;
    float angle = s.twist[j];
    if (params.use_twist && params.twist != 0.0) {
      const float arc = binding.arc_lengths(c)[j];
      float f = 0.0f;
      switch (params.twist_extension) {
        case TwistExtension::Extrapolate:
          f = arc / blended_length;
          break;
        case TwistExtension::Hold:
          f = std::min(arc, blended_length) / blended_length;
          break;
        case TwistExtension::Normalize:
          f = arc / std::max(curve_length, blended_length);
          break;
      }
      angle += static_cast<float>(params.twist) * f;
    }
    if (angle != 0.0f) {
      const float tn = s.tangent[j].norm();
      if (tn > 0.0f) v = rotate_about(v, s.tangent[j] / tn, angle);
    }
    out[j] = s.blend[j] + v;
  }
}

/// What the chain's fallback (a point whose direction has zero length) reads.
struct ChainContext {
  const blend::ChainBatch* batch;
  const Lanes* lanes;
  const int* lane_curve;
  const Capture* capture;
  const Binding* binding;
  const GuideRest* guides;
  const GuideState* anim;
};

/// blend::ChainFallback: the segment before preservation, then T_B (SPEC §5, step 2).
void chain_fallback(void* context, int lane, int j, float* point) {
  const ChainContext& x = *static_cast<const ChainContext*>(context);
  const blend::ChainLane& chain = x.batch->lanes[lane];
  const int stride = blend::padded_points(chain.n);
  const auto staged = [&](int k) {
    return Vec3f(chain.stage[k], chain.stage[stride + k], chain.stage[2 * stride + k]);
  };
  const int c = x.lane_curve[lane];
  const float* arc = x.binding->arc_lengths(c);
  const float l = arc[j] - arc[j - 1];
  Vec3f d = staged(j) - staged(j - 1);
  float len = d.norm();
  if (!(len > 0.0f)) {
    const Scratch& sc = (*x.lanes)[lane];
    d = sc.has_tangent ? sc.tangent[j]
                       : blended_tangent(*x.capture, *x.binding, *x.guides, *x.anim, c, j);
    len = d.norm();
  }
  const Vec3f previous(point[0], point[1], point[2]);
  const Vec3f p = len > 0.0f ? Vec3f(previous + d * (l / len)) : previous;
  point[0] = p.x();
  point[1] = p.y();
  point[2] = p.z();
}

/// Spreads the low 21 bits of x to every third bit (for a 63-bit Morton code).
std::uint64_t spread_bits(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

/// The curves ordered along a Morton (Z-order) curve of their roots in the groom's bounding
/// box, ties by index: curves next to each other in this order grow side by side and so share
/// guides. Deterministic for a given groom.
std::vector<int> morton_order(const CurveSet& groom) {
  const int curves_num = groom.curves_num();
  const auto positions = groom.positions();
  Eigen::AlignedBox3f box;
  for (int c = 0; c < curves_num; ++c) {
    if (groom.points(c).size > 0) box.extend(positions[groom.points(c).start]);
  }
  const Vec3f low = box.isEmpty() ? Vec3f::Zero() : box.min();
  const float extent = box.isEmpty() ? 0.0f : box.sizes().maxCoeff();
  const float scale = extent > 0.0f ? float((1 << 21) - 1) / extent : 0.0f;
  std::vector<std::pair<std::uint64_t, int>> keyed(curves_num);
  parallel_for(curves_num, 4096, [&](int begin, int end) {
    for (int c = begin; c < end; ++c) {
      std::uint64_t code = 0;
      if (groom.points(c).size > 0) {
        const Vec3f q = ((positions[groom.points(c).start] - low) * scale).cwiseMax(0.0f);
        const auto axis = [&](int k) {
          return spread_bits(static_cast<std::uint64_t>(std::min(q[k], float((1 << 21) - 1))));
        };
        code = axis(0) | axis(1) << 1 | axis(2) << 2;
      }
      keyed[c] = {code, c};
    }
  });
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order(curves_num);
  for (int i = 0; i < curves_num; ++i) order[i] = keyed[i].second;
  return order;
}

}  // namespace

Binding bind_groom(const CurveSet& groom_rest, const Capture& capture, const GuideRest& guides,
                   const Params& /*params: the binding is the same for every mode*/) {
  Binding b;
  const int points_num = groom_rest.points_num();
  const int curves_num = groom_rest.curves_num();
  b.first.assign(curves_num, 0);
  b.visits.reserve(curves_num);
  b.guide_ids.reserve(capture.guide_ids.size());
  b.guide_weights.reserve(capture.weights.size());
  int next = 0;
  std::int64_t segments_next = 0;
  for (const int c : morton_order(groom_rest)) {
    const IndexRange pts = groom_rest.points(c);
    const auto ids = capture.guides_of(c);
    const auto weights = capture.weights_of(c);
    b.first[c] = next;
    b.visits.push_back(
        {c, pts.start, pts.size, next, static_cast<int>(b.guide_ids.size()),
         static_cast<int>(ids.size()),
         static_cast<int>(std::min<std::int64_t>(segments_next, std::numeric_limits<int>::max()))});
    segments_next += std::int64_t(ids.size()) * blend::padded_points(pts.size);
    b.guide_ids.insert(b.guide_ids.end(), ids.begin(), ids.end());
    b.guide_weights.insert(b.guide_weights.end(), weights.begin(), weights.end());
    next += pts.size;
  }
  // Segments fit a byte when no guide has more than kMaxTabledSegment + 2 points (and the table
  // an int index).
  bool tabled = segments_next <= std::numeric_limits<int>::max();
  for (int g = 0; g < guides.guides_num(); ++g)
    tabled = tabled && guides.points(g).size <= blend::kMaxTabledSegment + 2;
  b.segments.assign(tabled ? static_cast<std::size_t>(segments_next) : 0, 0);
  b.fractions.assign(b.segments.size(), 0.0f);
  b.arc_length.assign(points_num, 0.0f);
  b.offset.assign(points_num, Vec3f::Zero());
  b.curve_length.assign(curves_num, 0.0f);
  b.blended_length.assign(curves_num, 0.0f);
  const auto positions = groom_rest.positions();
  KernelGuideBuffers rest_buffers;
  const blend::Guides kernel_rest = kernel_guides(guides, guides.state, nullptr, rest_buffers);
  parallel_for(curves_num, 256, [&](int begin, int end) {
    Scratch& s = thread_scratch();
    for (int visit = begin; visit < end; ++visit) {
      const Binding::Visit& v = b.visits[visit];
      const int c = v.curve;
      const Vec3f* rest = positions.data() + v.points_start;
      float* arc_out = b.arc_length.data() + v.first;
      Vec3f* offset_out = b.offset.data() + v.first;
      double arc = 0.0;
      for (int j = 0; j < v.points; ++j) {
        if (j > 0) arc += (rest[j] - rest[j - 1]).cast<double>().norm();
        arc_out[j] = static_cast<float>(arc);
      }
      b.curve_length[c] = static_cast<float>(arc);
      if (v.guides == 0) {
        std::copy_n(rest, v.points, offset_out);
        continue;
      }
      float blended = 0.0f;
      for (int i = 0; i < v.guides; ++i) {
        blended +=
            b.guide_weights[v.guides_first + i] * guides.length[b.guide_ids[v.guides_first + i]];
      }
      b.blended_length[c] = blended;
      s.reserve(v.points);
      // The rest blend by the same kernel as every frame's, so that rest guides give back the
      // rest groom to the bit (out, not used here, gets positions + blend).
      blend::Curve k = kernel_curve(b, v, rest, s.before.data(), s.blend.data());
      k.segments = nullptr;
      k.fractions = nullptr;
      std::uint8_t* segments = tabled ? b.segments.data() + v.segments_first : nullptr;
      float* fractions = tabled ? b.fractions.data() + v.segments_first : nullptr;
      k.segments_out = segments;
      k.fractions_out = fractions;
      blend::kernel().blend(kernel_rest, k, s.work.data(), false, false);
      for (int j = 0; j < v.points; ++j) offset_out[j] = rest[j] - s.blend[j];
      if (segments != nullptr && v.points > 0) {
        // Past the last point each row repeats its segment (the wider lanes read them).
        const int row = blend::padded_points(v.points);
        for (int i = 0; i < v.guides; ++i) {
          std::uint8_t* r = segments + i * row;
          std::fill(r + v.points, r + row, r[v.points - 1]);
          float* f = fractions + i * row;
          std::fill(f + v.points, f + row, f[v.points - 1]);
        }
      }
    }
  });
  for (int c = 0; c < curves_num; ++c)
    b.longest_curve = std::max(b.longest_curve, groom_rest.points(c).size);
  return b;
}

void deform_groom(const DeformInputs& in, const DeformOutputs& to) {
  const CurveSet& groom_rest = in.groom_rest;
  const Capture& capture = in.capture;
  const Binding& binding = in.binding;
  const GuideRest& guides = in.guides;
  const GuideState& anim = in.anim;
  const Params& params = in.params;
  const std::span<const Vec3f> root_targets = in.root_targets;
  const GuideMotion* motion = in.motion;
  const std::span<Vec3f> r_positions = to.positions;
  const std::span<Vec3f> r_velocity = to.velocity;
  const std::span<Vec3f> r_acceleration = to.acceleration;
  DeformStats* const r_stats = to.stats;
  const int curves_num = groom_rest.curves_num();
  if (motion != nullptr && motion->mode == VelocityMode::None) motion = nullptr;
  HAIR_CHECK(motion == nullptr || static_cast<int>(r_velocity.size()) == groom_rest.points_num());
  const bool want_accel =
      motion != nullptr && motion->mode == VelocityMode::Centred && !r_acceleration.empty();
  HAIR_CHECK_EQ(static_cast<int>(r_positions.size()), groom_rest.points_num());
  HAIR_CHECK(root_targets.empty() || static_cast<int>(root_targets.size()) == curves_num);
  HAIR_CHECK_EQ(static_cast<int>(binding.visits.size()), curves_num);
  const bool swing = params.mode != DeformMode::Translate;
  const bool preserve = params.mode == DeformMode::SwingSlide ||
                        (params.mode == DeformMode::Translate && params.preserve_length);
  const bool tighten = params.tightening > 0.0;
  const float tightening = static_cast<float>(params.tightening);
  // The quality statistics only when asked for; with length preservation and no tightening
  // after it, the segment lengths are measured in the follow-the-leader chain itself.
  const bool want_stats = r_stats != nullptr;
  const bool stats_in_chain = want_stats && preserve && !tighten;
  const bool stats_after = want_stats && !stats_in_chain;
  const auto rest_positions = groom_rest.positions();
  // Without any twist: the blend kernel.
  const bool packed_path = anim.twist.empty() && !(params.use_twist && params.twist != 0.0);
  thread_local KernelGuideBuffers guide_buffers;
  const blend::Guides kernel_anim =
      packed_path ? kernel_guides(guides, anim, motion, guide_buffers) : blend::Guides{};
  const blend::Kernel& run_kernel = blend::kernel();
  // The blended guide itself is read after the displacement by tightening (and by the twisted
  // path's velocity; the kernel's transport reads its own sums).
  const bool blend_wanted = tighten || (motion != nullptr && !packed_path);

  // Per chunk maxima, reduced in chunk order afterwards (max is order-independent anyway).
  constexpr int kGrain = 128;
  const int chunks = (curves_num + kGrain - 1) / kGrain;
  // Reused across calls (resize keeps the capacity): no allocation after the first frame.
  // (The calling thread's buffers, bound here: inside the parallel loop a thread_local name
  // would mean each worker's own.)
  thread_local std::vector<float> segment_error_buffer;
  thread_local std::vector<float> tightening_buffer;
  std::vector<float>& chunk_segment_error = segment_error_buffer;
  std::vector<float>& chunk_tightening = tightening_buffer;
  chunk_segment_error.assign(std::max(chunks, 1), 0.0f);
  chunk_tightening.assign(std::max(chunks, 1), 0.0f);
  // Lane buffers per arena slot, all sized here for the longest curve: whichever threads the
  // scheduler uses in a later frame, none of them allocates.
  thread_local std::vector<Lanes> slot_lanes_buffer;
  std::vector<Lanes>& slot_lanes = slot_lanes_buffer;
  const int slots = std::max(1, tbb::this_task_arena::max_concurrency());
  if (static_cast<int>(slot_lanes.size()) < slots) slot_lanes.resize(slots);
  int longest_curve = binding.longest_curve;
  if (longest_curve == 0) {
    for (int c = 0; c < curves_num; ++c)
      longest_curve = std::max(longest_curve, groom_rest.points(c).size);
  }
  for (Lanes& l : slot_lanes) {
    for (Scratch& s : l) s.reserve(longest_curve);
  }

  parallel_for(chunks, 1, [&](int chunk_begin, int chunk_end) {
    const int slot = tbb::this_task_arena::current_thread_index();
    Lanes& lanes = slot_lanes[slot >= 0 && slot < static_cast<int>(slot_lanes.size()) ? slot : 0];
    for (int chunk = chunk_begin; chunk < chunk_end; ++chunk) {
      float max_segment_error = 0.0f;
      float max_move = 0.0f;
      const int v_end = std::min(curves_num, (chunk + 1) * kGrain);
      // Curves go through in batches so that the follow-the-leader chains of several curves,
      // each a sequence of dependent square roots, run interleaved instead of one after another.
      for (int batch = chunk * kGrain; batch < v_end; batch += kBatch) {
        const int batch_end = std::min(v_end, batch + kBatch);
        int lane_curve[kBatch];
        const Binding::Visit* lane_visit[kBatch];
        int lanes_used = 0;
        for (int visit = batch; visit < batch_end; ++visit) {
          const Binding::Visit& v = binding.visits[visit];
          const int c = v.curve;
          const IndexRange pts{v.points_start, v.points};
          const int n = pts.size;
          if (v.guides == 0) {
            std::copy_n(rest_positions.data() + pts.start, n, r_positions.data() + pts.start);
            if (motion != nullptr) std::fill_n(r_velocity.data() + pts.start, n, Vec3f::Zero());
            if (want_accel) std::fill_n(r_acceleration.data() + pts.start, n, Vec3f::Zero());
            continue;
          }
          Scratch& s = lanes[lanes_used];
          lane_visit[lanes_used] = &v;
          lane_curve[lanes_used++] = c;
          s.reserve(n);
          // The finished points are written to the scratch, then streamed to the output. With
          // length preservation the displaced points are the chain's input, staged in the
          // scratch (structure of arrays), and the chain writes the finished ones.
          const int stride = blend::padded_points(n);
          float* stage = s.stage.data();
          Vec3f* out = s.placed.data();
          Vec3f* displaced = preserve ? s.before.data() : out;
          if (packed_path) {
            s.has_tangent = false;
            if (visit + kPrefetchAhead < curves_num) {
              // Its guides, and the output lines it will write (curves in visit order land
              // anywhere in the output).
              const Binding::Visit& ahead = binding.visits[visit + kPrefetchAhead];
              prefetch_guides(binding, ahead, guides, kernel_anim, swing);
              prefetch_line_ends(r_positions.data() + ahead.points_start, ahead.points);
              if (motion != nullptr) {
                prefetch_line_ends(r_velocity.data() + ahead.points_start, ahead.points);
                if (want_accel)
                  prefetch_line_ends(r_acceleration.data() + ahead.points_start, ahead.points);
              }
              prefetch_lines(binding.offset.data() + ahead.first,
                             binding.offset.data() + ahead.first + ahead.points);
              prefetch_lines(binding.arc_length.data() + ahead.first,
                             binding.arc_length.data() + ahead.first + ahead.points);
            }
            if (visit + kPrefetchSoon < curves_num) {
              // Asked for again shortly before use: what the curves read once, streamed in
              // visit order, has mostly left the first-level cache since the request
              // kPrefetchAhead curves before (each curve brings in its guides' windows too).
              const Binding::Visit& soon = binding.visits[visit + kPrefetchSoon];
              if (!binding.segments.empty()) {
                const std::size_t entries =
                    std::size_t(soon.guides) * blend::padded_points(soon.points);
                const std::uint8_t* segments = binding.segments.data() + soon.segments_first;
                prefetch_lines(segments, segments + entries);
                const float* fractions = binding.fractions.data() + soon.segments_first;
                prefetch_lines(fractions, fractions + entries);
              }
              prefetch_lines(binding.offset.data() + soon.first,
                             binding.offset.data() + soon.first + soon.points);
            }
            blend::Curve k = kernel_curve(binding, v, binding.offset.data() + v.first, out,
                                          blend_wanted ? s.blend.data() : nullptr);
            if (preserve) k.stage = stage;
            run_kernel.blend(kernel_anim, k, s.work.data(), swing, motion != nullptr);
          } else {
            // Twist: the general reading (tangents, twist values), then the displacement.
            blend_curve(capture, binding, guides, anim, params, c, pts, s,
                        swing || motion != nullptr, motion);
            displace_twisted(binding, params, swing, c, pts, s, displaced);
            if (preserve) {
              const float* arc = binding.arc_lengths(c);
              for (int j = 0; j < n; ++j) {
                stage[j] = displaced[j].x();
                stage[stride + j] = displaced[j].y();
                stage[2 * stride + j] = displaced[j].z();
                stage[3 * stride + j] = arc[j];
              }
            }
          }
          if (!root_targets.empty() && n > 0) {
            if (preserve) {
              const Vec3f shift =
                  root_targets[c] - Vec3f(stage[0], stage[stride], stage[2 * stride]);
              for (int j = 0; j < n; ++j) {
                stage[j] += shift.x();
                stage[stride + j] += shift.y();
                stage[2 * stride + j] += shift.z();
              }
            } else {
              const Vec3f shift = root_targets[c] - displaced[0];
              for (int j = 0; j < n; ++j) displaced[j] += shift;
            }
          }
        }
        IndexRange lane_pts[kBatch];
        const float* lane_arc[kBatch];
        for (int lane = 0; lane < kBatch; ++lane) {
          lane_pts[lane] = lane < lanes_used ? IndexRange{lane_visit[lane]->points_start,
                                                          lane_visit[lane]->points}
                                             : IndexRange{0, 0};
          lane_arc[lane] =
              lane < lanes_used ? binding.arc_length.data() + lane_visit[lane]->first : nullptr;
        }
        if (preserve) {
          // Follow-the-leader from the root, the batch's curves side by side in the kernel's
          // lanes (a dependent square root and division per point and lane).
          blend::ChainBatch chain;
          chain.count = lanes_used;
          for (int lane = 0; lane < lanes_used; ++lane) {
            chain.lanes[lane] = {lanes[lane].stage.data(), lane_pts[lane].size,
                                 lanes[lane].placed.data()->data()};
          }
          ChainContext context{&chain, &lanes, lane_curve, &capture, &binding, &guides, &anim};
          chain.fallback = &chain_fallback;
          chain.context = &context;
          chain.stats = stats_in_chain;
          max_segment_error = std::max(max_segment_error, run_kernel.chain(chain));
        }
        for (int lane = 0; lane < lanes_used; ++lane) {
          const IndexRange pts = lane_pts[lane];
          Scratch& s = lanes[lane];
          // The points are finished in the scratch, then streamed to the output: the output
          // lines are written whole, never read.
          Vec3f* out = s.placed.data();
          const int n = pts.size;
          if (tighten) {
            for (int j = 0; j < n; ++j) {
              const float d_rest = binding.offset[lane_visit[lane]->first + j].norm();
              const Vec3f r = out[j] - s.blend[j];
              const float d_anim = r.norm();
              if (d_anim > d_rest) {
                const float scale = 1.0f + (d_rest / d_anim - 1.0f) * tightening;
                const Vec3f moved = s.blend[j] + r * scale;
                max_move = std::max(max_move, (moved - out[j]).norm());
                out[j] = moved;
              }
            }
          }
          for (int j = 1; stats_after && j < n; ++j) {
            const float l = lane_arc[lane][j] - lane_arc[lane][j - 1];
            if (l > 0.0f) {
              max_segment_error =
                  std::max(max_segment_error, std::abs((out[j] - out[j - 1]).norm() - l) / l);
            }
          }
          if (motion != nullptr) {
            // Rigid transport about the blended guide (SPEC §6); translate moves with v_B only.
            Vec3f* v_out = r_velocity.data() + pts.start;
            Vec3f* a_out = want_accel ? r_acceleration.data() + pts.start : nullptr;
            if (packed_path) {
              // In lanes, from the sums the kernel left in the workspace.
              run_kernel.transport(
                  s.work.data(), n, out->data(), swing, s.placed_velocity.data()->data(),
                  a_out != nullptr ? s.placed_acceleration.data()->data() : nullptr);
              blend::stream_floats(s.placed_velocity.data()->data(), v_out->data(),
                                   3 * std::size_t(n));
              if (a_out != nullptr) {
                blend::stream_floats(s.placed_acceleration.data()->data(), a_out->data(),
                                     3 * std::size_t(n));
              }
            } else {
              for (int j = 0; j < n; ++j) {
                if (!swing) {
                  v_out[j] = s.velocity[j];
                  if (a_out != nullptr) a_out[j] = s.acceleration[j];
                  continue;
                }
                const Vec3f r = out[j] - s.blend[j];
                const Vec3f& w = s.angular_velocity[j];
                v_out[j] = s.velocity[j] + w.cross(r);
                if (a_out != nullptr) {
                  a_out[j] =
                      s.acceleration[j] + s.angular_acceleration[j].cross(r) + w.cross(w.cross(r));
                }
              }
            }
          }
          blend::stream_floats(out->data(), (r_positions.data() + pts.start)->data(),
                               3 * std::size_t(n));
        }
      }
      chunk_segment_error[chunk] = max_segment_error;
      chunk_tightening[chunk] = max_move;
    }
    // The preserved points, and the transport's v and accel, bypass the caches.
    blend::fence_streamed();
  });
  if (r_stats != nullptr) {
    r_stats->max_segment_error =
        *std::max_element(chunk_segment_error.begin(), chunk_segment_error.end());
    r_stats->max_tightening_move =
        *std::max_element(chunk_tightening.begin(), chunk_tightening.end());
  }
}

const char* blend_kernel_name() { return blend::kernel_name(); }

bool use_blend_kernel(std::string_view name) { return blend::use_kernel(name); }

BlendedGuide blended_guide(const Capture& capture, const Binding& binding, const GuideRest& guides,
                           const GuideState& anim, const CurveSet& groom_rest, int curve_i) {
  BlendedGuide out;
  const IndexRange pts = groom_rest.points(curve_i);
  out.rest.assign(pts.size, Vec3f::Zero());
  out.anim.assign(pts.size, Vec3f::Zero());
  out.extended.assign(pts.size, 0);
  const auto ids = capture.guides_of(curve_i);
  const auto weights = capture.weights_of(curve_i);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (int j = 0; j < pts.size; ++j) {
      const float u = binding.arc_lengths(curve_i)[j] / guides.length[ids[i]];
      const GuideSample r = sample_guide(guides, guides.state, ids[i], u);
      const GuideSample a = sample_guide(guides, anim, ids[i], u);
      out.rest[j] += weights[i] * r.position;
      out.anim[j] += weights[i] * a.position;
      out.extended[j] = out.extended[j] || a.extended;
    }
  }
  return out;
}

}  // namespace hair
