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

#include "binding_layout.h"
#include "deform_scalar.h"
#include "kernel/blend.h"
#include "line_storage.h"
#include "parallel.h"
#include "per_thread.h"

namespace hair {
namespace {

/// Per-thread buffers, grown to the longest curve once and then reused.
struct Scratch {
  /// The blended guide at the curve's points (read by tightening).
  std::vector<Vec3f> blend;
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
    blend.resize(n);
  }
};

Scratch& thread_scratch() { return detail::per_thread<Scratch>(); }

/// Curves deformed together (see the batch loop in deform_groom).
constexpr int kBatch = blend::kChainLanes;
/// How many curves ahead the guides a curve reads are prefetched.
constexpr int kPrefetchAhead = 8;
/// Curves ahead of the one being deformed whose segments and offsets are asked for a second time.
constexpr int kPrefetchSoon = 2;
using Lanes = std::array<Scratch, kBatch>;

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
blend::Curve kernel_curve(const Binding::Layout& binding, const Binding::Layout::Visit& v,
                          const Vec3f* offset, Vec3f* out, Vec3f* blend) {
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
/// The prefetch helpers are always inlined: GCC 12 at -O3 takes a function that does nothing
/// but prefetch for one without side effects and drops the calls to it.
[[gnu::always_inline]] inline void prefetch_lines(const void* begin, const void* end) {
  const char* p = static_cast<const char*>(begin);
  const char* e = static_cast<const char*>(end);
  for (; p < e; p += 64) __builtin_prefetch(p, 0, 3);
  if (e > begin) __builtin_prefetch(e - 1, 0, 3);
}

/// Asks for the first and last line of n points to be written: the partial lines of a range
/// blend::stream_floats writes.
[[gnu::always_inline]] inline void prefetch_line_ends(const Vec3f* points, int n) {
  if (n <= 0) return;
  __builtin_prefetch(points, 1, 3);
  __builtin_prefetch(reinterpret_cast<const char*>(points + n) - 1, 1, 3);
}

/// What the chain's fallback (a point whose direction has zero length) reads.
struct ChainContext {
  const blend::ChainBatch* batch;
  const int* lane_curve;
  const DeformInputs* in;
};

/// blend::ChainFallback: the step of the reference (SPEC §5.2: the segment before preservation,
/// then T_B, read by the scalar path).
void chain_fallback(void* context, int lane, int j, float* point) {
  const ChainContext& x = *static_cast<const ChainContext*>(context);
  const DeformInputs& in = *x.in;
  const blend::ChainLane& chain = x.batch->lanes[lane];
  const int stride = blend::padded_points(chain.n);
  const auto staged = [&](int k) {
    return reference::Vec3(chain.stage[k], chain.stage[stride + k], chain.stage[2 * stride + k]);
  };
  const int c = x.lane_curve[lane];
  const float* arc = in.binding.arc_lengths(c).data();
  const reference::Vec3 tangent = scalar::blend_point(in.groom_rest, in.capture, in.binding,
                                                      in.guides, in.anim, nullptr, in.params, c, j)
                                      .tangent;
  const reference::Vec3 p =
      reference::preserve_step(reference::Vec3(point[0], point[1], point[2]), staged(j - 1),
                               staged(j), double(arc[j]) - double(arc[j - 1]), tangent);
  point[0] = static_cast<float>(p.x());
  point[1] = static_cast<float>(p.y());
  point[2] = static_cast<float>(p.z());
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
  Binding::Layout b;
  const int points_num = groom_rest.points_num();
  const int curves_num = groom_rest.curves_num();
  b.first.assign(curves_num, 0);
  b.count.assign(curves_num, 0);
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
    b.count[c] = pts.size;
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
      const Binding::Layout::Visit& v = b.visits[visit];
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
      blend::Curve k = kernel_curve(b, v, rest, s.placed.data(), s.blend.data());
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
  return Binding(std::move(b));
}

namespace {

/// One frame of the kernel path: what every batch of curves reads, and the SPEC steps run on a
/// batch (the curves of one batch sit side by side in the lanes of the length chain).
class KernelFrame {
 public:
  KernelFrame(const DeformInputs& in, const DeformOutputs& to)
      : in_(in),
        to_(to),
        motion_(in.motion != nullptr && in.motion->mode != VelocityMode::None ? in.motion
                                                                              : nullptr),
        want_accel_(motion_ != nullptr && motion_->mode == VelocityMode::Centred &&
                    !to.acceleration.empty()),
        swing_(in.params.mode != DeformMode::Translate),
        preserve_(in.params.mode == DeformMode::SwingSlide ||
                  (in.params.mode == DeformMode::Translate && in.params.preserve_length)),
        tighten_(in.params.tightening > 0.0),
        // With length preservation and no tightening after it, the segment lengths are measured
        // in the follow-the-leader chain itself.
        stats_in_chain_(to.stats != nullptr && preserve_ && !tighten_),
        stats_after_(to.stats != nullptr && !stats_in_chain_),
        kernel_(blend::kernel()) {
    guides_ = kernel_guides(in.guides, in.anim, motion_, detail::per_thread<KernelGuideBuffers>());
  }

  /// SPEC §3 and §5 for the batch's curves (visits [begin, end)): the blended guide and the
  /// displacement (the kernel), then root attachment (§5.1). Uncaptured curves are written at
  /// rest here; the others take the next lanes. Returns how many did.
  int displace(int begin, int end, Lanes& lanes, const Binding::Layout::Visit** r_visits) const;
  /// §5.2 for the batch's lanes; returns the worst segment error when measured in the chain.
  float preserve_lengths(Lanes& lanes, const Binding::Layout::Visit* const* visits,
                         int count) const;
  /// §5.3, the statistics, §6 and the output of one lane's curve. Updates the maxima.
  void finish(Scratch& s, const Binding::Layout::Visit& v, float& r_segment_error,
              float& r_move) const;

  bool preserve() const { return preserve_; }

 private:
  [[gnu::always_inline]] inline void prefetch(int visit) const;

  const DeformInputs& in_;
  const DeformOutputs& to_;
  const GuideMotion* motion_;
  const bool want_accel_;
  const bool swing_;
  const bool preserve_;
  const bool tighten_;
  const bool stats_in_chain_;
  const bool stats_after_;
  const blend::Kernel& kernel_;
  blend::Guides guides_;
};

void KernelFrame::prefetch(int visit) const {
  const Binding::Layout& binding = in_.binding.layout();
  const int curves_num = static_cast<int>(binding.visits.size());
  if (visit + kPrefetchAhead < curves_num) {
    // The output lines it will write (curves in visit order land anywhere in the output) and
    // its binding data. Its guides are not asked for: that was slower (docs/PERFORMANCE.md).
    const Binding::Layout::Visit& ahead = binding.visits[visit + kPrefetchAhead];
    prefetch_line_ends(to_.positions.data() + ahead.points_start, ahead.points);
    if (motion_ != nullptr) {
      prefetch_line_ends(to_.velocity.data() + ahead.points_start, ahead.points);
      if (want_accel_)
        prefetch_line_ends(to_.acceleration.data() + ahead.points_start, ahead.points);
    }
    prefetch_lines(binding.offset.data() + ahead.first,
                   binding.offset.data() + ahead.first + ahead.points);
    prefetch_lines(binding.arc_length.data() + ahead.first,
                   binding.arc_length.data() + ahead.first + ahead.points);
  }
  if (visit + kPrefetchSoon < curves_num) {
    // Asked for again shortly before use: what the curves read once, streamed in visit order,
    // has mostly left the first-level cache since the request kPrefetchAhead curves before
    // (each curve brings in its guides' windows too).
    const Binding::Layout::Visit& soon = binding.visits[visit + kPrefetchSoon];
    if (!binding.segments.empty()) {
      const std::size_t entries = std::size_t(soon.guides) * blend::padded_points(soon.points);
      const std::uint8_t* segments = binding.segments.data() + soon.segments_first;
      prefetch_lines(segments, segments + entries);
      const float* fractions = binding.fractions.data() + soon.segments_first;
      prefetch_lines(fractions, fractions + entries);
    }
    prefetch_lines(binding.offset.data() + soon.first,
                   binding.offset.data() + soon.first + soon.points);
  }
}

int KernelFrame::displace(int begin, int end, Lanes& lanes,
                          const Binding::Layout::Visit** r_visits) const {
  const Binding::Layout& binding = in_.binding.layout();
  const auto rest_positions = in_.groom_rest.positions();
  int used = 0;
  for (int visit = begin; visit < end; ++visit) {
    const Binding::Layout::Visit& v = binding.visits[visit];
    const int n = v.points;
    if (v.guides == 0) {
      std::copy_n(rest_positions.data() + v.points_start, n, to_.positions.data() + v.points_start);
      if (motion_ != nullptr) std::fill_n(to_.velocity.data() + v.points_start, n, Vec3f::Zero());
      if (want_accel_) std::fill_n(to_.acceleration.data() + v.points_start, n, Vec3f::Zero());
      continue;
    }
    Scratch& s = lanes[used];
    r_visits[used++] = &v;
    s.reserve(n);
    prefetch(visit);
    // The finished points are written to the scratch, then streamed to the output. With length
    // preservation the displaced points are the chain's input, staged in the scratch (structure
    // of arrays), and the chain writes the finished ones.
    const int stride = blend::padded_points(n);
    float* stage = s.stage.data();
    Vec3f* out = s.placed.data();
    blend::Curve k = kernel_curve(binding, v, binding.offset.data() + v.first, out,
                                  tighten_ ? s.blend.data() : nullptr);
    if (preserve_) k.stage = stage;
    kernel_.blend(guides_, k, s.work.data(), swing_, motion_ != nullptr);
    if (in_.root_targets.empty() || n == 0) continue;
    const Vec3f& target = in_.root_targets[v.curve];
    if (preserve_) {
      const Vec3f shift = target - Vec3f(stage[0], stage[stride], stage[2 * stride]);
      for (int j = 0; j < n; ++j) {
        stage[j] += shift.x();
        stage[stride + j] += shift.y();
        stage[2 * stride + j] += shift.z();
      }
    } else {
      const Vec3f shift = target - out[0];
      for (int j = 0; j < n; ++j) out[j] += shift;
    }
  }
  return used;
}

float KernelFrame::preserve_lengths(Lanes& lanes, const Binding::Layout::Visit* const* visits,
                                    int count) const {
  // Follow-the-leader from the root, the batch's curves side by side in the kernel's lanes (a
  // dependent square root and division per point and lane).
  blend::ChainBatch chain;
  chain.count = count;
  int lane_curve[kBatch];
  for (int lane = 0; lane < count; ++lane) {
    chain.lanes[lane] = {lanes[lane].stage.data(), visits[lane]->points,
                         lanes[lane].placed.data()->data()};
    lane_curve[lane] = visits[lane]->curve;
  }
  ChainContext context{&chain, lane_curve, &in_};
  chain.fallback = &chain_fallback;
  chain.context = &context;
  chain.stats = stats_in_chain_;
  return kernel_.chain(chain);
}

void KernelFrame::finish(Scratch& s, const Binding::Layout::Visit& v, float& r_segment_error,
                         float& r_move) const {
  const Binding::Layout& binding = in_.binding.layout();
  // The points are finished in the scratch, then streamed to the output: the output lines are
  // written whole, never read.
  Vec3f* out = s.placed.data();
  const int n = v.points;
  if (tighten_) {
    const float tightening = static_cast<float>(in_.params.tightening);
    for (int j = 0; j < n; ++j) {
      const float d_rest = binding.offset[v.first + j].norm();
      const Vec3f r = out[j] - s.blend[j];
      const float d_anim = r.norm();
      if (d_anim > d_rest) {
        const float scale = 1.0f + (d_rest / d_anim - 1.0f) * tightening;
        const Vec3f moved = s.blend[j] + r * scale;
        r_move = std::max(r_move, (moved - out[j]).norm());
        out[j] = moved;
      }
    }
  }
  const float* arc = binding.arc_length.data() + v.first;
  for (int j = 1; stats_after_ && j < n; ++j) {
    const float l = arc[j] - arc[j - 1];
    if (l > 0.0f)
      r_segment_error = std::max(r_segment_error, std::abs((out[j] - out[j - 1]).norm() - l) / l);
  }
  if (motion_ != nullptr) {
    // Rigid transport about the blended guide (SPEC §6; translate moves with v_B only), in
    // lanes from the sums the kernel left in the workspace.
    float* velocity = s.placed_velocity.data()->data();
    float* acceleration = want_accel_ ? s.placed_acceleration.data()->data() : nullptr;
    kernel_.transport(s.work.data(), n, out->data(), swing_, velocity, acceleration);
    blend::stream_floats(velocity, (to_.velocity.data() + v.points_start)->data(),
                         3 * std::size_t(n));
    if (acceleration != nullptr) {
      blend::stream_floats(acceleration, (to_.acceleration.data() + v.points_start)->data(),
                           3 * std::size_t(n));
    }
  }
  blend::stream_floats(out->data(), (to_.positions.data() + v.points_start)->data(),
                       3 * std::size_t(n));
}

/// Per-thread lane buffers, one set per arena slot, all sized for the longest curve: whichever
/// threads the scheduler uses in a later frame, none of them allocates.
std::vector<Lanes>& slot_lanes(const DeformInputs& in) {
  std::vector<Lanes>& lanes = detail::per_thread<std::vector<Lanes>>();
  const int slots = std::max(1, tbb::this_task_arena::max_concurrency());
  if (static_cast<int>(lanes.size()) < slots) lanes.resize(slots);
  int longest = in.binding.longest_curve();
  if (longest == 0) {
    for (int c = 0; c < in.groom_rest.curves_num(); ++c)
      longest = std::max(longest, in.groom_rest.points(c).size);
  }
  for (Lanes& l : lanes) {
    for (Scratch& s : l) s.reserve(longest);
  }
  return lanes;
}

}  // namespace

void deform_groom(const DeformInputs& in, const DeformOutputs& to) {
  const int curves_num = in.groom_rest.curves_num();
  const bool motion = in.motion != nullptr && in.motion->mode != VelocityMode::None;
  HAIR_CHECK(!motion || static_cast<int>(to.velocity.size()) == in.groom_rest.points_num());
  HAIR_CHECK_EQ(static_cast<int>(to.positions.size()), in.groom_rest.points_num());
  HAIR_CHECK(in.root_targets.empty() || static_cast<int>(in.root_targets.size()) == curves_num);
  HAIR_CHECK_EQ(in.binding.curves_num(), curves_num);
  // With twist (the attribute or the parameter): the scalar path; else the SIMD kernel.
  if (!in.anim.twist.empty() || (in.params.use_twist && in.params.twist != 0.0)) {
    scalar::deform_groom_scalar(in, to);
    return;
  }
  const KernelFrame frame(in, to);
  std::vector<Lanes>& lanes_of_slot = slot_lanes(in);
  // Per chunk maxima of the statistics, reduced afterwards (max is order-independent). The
  // calling thread's buffers, reused: no allocation after the first frame.
  constexpr int kGrain = 128;
  const int chunks = (curves_num + kGrain - 1) / kGrain;
  std::vector<float>& segment_error =
      detail::per_thread<std::vector<float>, struct ChunkSegmentError>();
  std::vector<float>& move = detail::per_thread<std::vector<float>, struct ChunkMove>();
  segment_error.assign(std::max(chunks, 1), 0.0f);
  move.assign(std::max(chunks, 1), 0.0f);

  parallel_for(chunks, 1, [&](int chunk_begin, int chunk_end) {
    const int slot = tbb::this_task_arena::current_thread_index();
    Lanes& lanes =
        lanes_of_slot[slot >= 0 && slot < static_cast<int>(lanes_of_slot.size()) ? slot : 0];
    for (int chunk = chunk_begin; chunk < chunk_end; ++chunk) {
      const int chunk_end_visit = std::min(curves_num, (chunk + 1) * kGrain);
      // Curves go through in batches so that the follow-the-leader chains of several curves,
      // each a sequence of dependent square roots, run interleaved instead of one after another.
      for (int batch = chunk * kGrain; batch < chunk_end_visit; batch += kBatch) {
        const Binding::Layout::Visit* visits[kBatch];
        const int used =
            frame.displace(batch, std::min(chunk_end_visit, batch + kBatch), lanes, visits);
        if (frame.preserve()) {
          segment_error[chunk] =
              std::max(segment_error[chunk], frame.preserve_lengths(lanes, visits, used));
        }
        for (int lane = 0; lane < used; ++lane)
          frame.finish(lanes[lane], *visits[lane], segment_error[chunk], move[chunk]);
      }
    }
    // The preserved points, and the transport's v and accel, bypass the caches.
    blend::fence_streamed();
  });
  if (to.stats != nullptr) {
    to.stats->max_segment_error = *std::max_element(segment_error.begin(), segment_error.end());
    to.stats->max_tightening_move = *std::max_element(move.begin(), move.end());
  }
}

Binding::Binding() : layout_(std::make_unique<Layout>()) {}
Binding::Binding(Layout layout) : layout_(std::make_unique<Layout>(std::move(layout))) {}
Binding::Binding(const Binding& other) : layout_(std::make_unique<Layout>(*other.layout_)) {}
Binding& Binding::operator=(const Binding& other) {
  if (this != &other) *layout_ = *other.layout_;
  return *this;
}
Binding::Binding(Binding&& other) noexcept = default;
Binding& Binding::operator=(Binding&& other) noexcept = default;
Binding::~Binding() = default;

int Binding::curves_num() const { return static_cast<int>(layout_->first.size()); }
float Binding::curve_length(int c) const { return layout_->curve_length[c]; }
float Binding::blended_length(int c) const { return layout_->blended_length[c]; }
std::span<const float> Binding::arc_lengths(int c) const {
  return {layout_->arc_lengths(c), static_cast<std::size_t>(layout_->count[c])};
}
std::span<const Vec3f> Binding::offsets(int c) const {
  return {layout_->offsets(c), static_cast<std::size_t>(layout_->count[c])};
}
int Binding::longest_curve() const { return layout_->longest_curve; }

const char* blend_kernel_name() { return blend::kernel_name(); }

bool use_blend_kernel(std::string_view name) { return blend::use_kernel(name); }

BlendedGuide blended_guide(const Capture& capture, const Binding& binding, const GuideRest& guides,
                           const GuideState& anim, const CurveSet& groom_rest, int curve_i) {
  BlendedGuide out;
  const int n = groom_rest.points(curve_i).size;
  out.rest.resize(n);
  out.anim.resize(n);
  out.extended.resize(n);
  for (int j = 0; j < n; ++j) {
    bool past_tip = false;
    const reference::BlendedGuide b = scalar::blend_point(
        groom_rest, capture, binding, guides, anim, nullptr, Params(), curve_i, j, &past_tip);
    out.rest[j] = b.rest.cast<float>();
    out.anim[j] = b.anim.cast<float>();
    out.extended[j] = past_tip;
  }
  return out;
}

}  // namespace hair
