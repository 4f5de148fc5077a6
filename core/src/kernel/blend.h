/// \file
/// The SIMD kernel's interface: the untwisted per-curve blend and displacement, the motion
/// transport (blend_kernel.h) and follow-the-leader (chain_kernel.h), behind plain structs so
/// that its compiled copies — any CPU, AVX2 and AVX-512 — need nothing but these declarations;
/// the dispatch (dispatch.cc) picks the copy the CPU runs.
#pragma once

#include <cstddef>
#include <string_view>

namespace hair::blend {

/// A guide's extension past its tip (the fields of hair::GuideExtension).
struct Extension {
  float tip[3];
  float b[3];
  float c[3];
  float length;
  float step;
  /// 1 / step (0 without a table).
  float inv_step;
  int table_offset;
  int table_size;
};

/// The columns of Guides::columns: position, rest u, 1 / du of the segment that starts at
/// the point, rotation.
enum Column {
  kColumnX,
  kColumnY,
  kColumnZ,
  kColumnU,
  kColumnInvDu,
  kColumnQx,
  kColumnQy,
  kColumnQz,
  kColumnQw,
  kColumns
};
/// Rows of motion (GuideMotion::packed's 12 floats) after a guide's columns.
constexpr int kMotionColumns = 12;
/// Floats per Guides::segment_records entry.
constexpr int kSegmentRecordFloats = 16;
/// Floats per Guides::motion_records entry.
constexpr int kMotionRecordFloats = 24;
/// Floats read past a guide's last point in a column window (Guides::columns).
constexpr int kColumnPadding = 32;

/// The guides of one frame as the kernel reads them.
struct Guides {
  /// Per guide point x, y, z, rest u (GuideState::points4) and the rotation x, y, z, w.
  const float* points = nullptr;
  const float* rotations = nullptr;
  /// Per guide point 1 / (u[k+1] - u[k]) (GuideRest::inv_du).
  const float* inv_du = nullptr;
  /// GuideMotion::packed as floats (12 per guide point), or null.
  const float* motion = nullptr;
  /// GuideMotion::tip_linear as floats (48 per guide), or null.
  const float* tip_linear = nullptr;
  /// With segment_records and motion: per guide point i its motion segment as
  /// kMotionRecordFloats floats, the packed motion m_i and the difference m_{i+1} - m_i (0 at
  /// a guide's last point) in the order m[0..7], d[0..7], m[8..11], d[8..11], so that every
  /// load of a record lies within a 64-byte line.
  const float* motion_records = nullptr;
  /// Guide g's points are [offsets[g], offsets[g + 1]).
  const int* offsets = nullptr;
  /// Rest parameter u per guide point.
  const float* u = nullptr;
  /// Per guide, a table of segment starts by u and the u after each (GuideRest::segment_table,
  /// segment_next); walk[g] != 0: a lower bound only, walk forward from it.
  const int* lut = nullptr;
  const float* lut_next = nullptr;
  const int* lut_offsets = nullptr;
  const unsigned char* walk = nullptr;
  /// When not null, the guide points once more, guide by guide as rows, for kernels that read
  /// windows of them (Kernel::reads_columns): guide g's rows start at columns + column_offsets[g],
  /// row k (a Column; then, with motion_columns, the 12 floats of the motion records) at
  /// + k * padded_points(n_g) for a guide of n_g points, its first n_g floats the points'. The
  /// rows start on 64-byte lines; kColumnPadding floats follow the last guide's.
  const float* columns = nullptr;
  const int* column_offsets = nullptr;
  bool motion_columns = false;
  /// When not null (Kernel::reads_segment_records), per guide point i its segment to the next
  /// point as kSegmentRecordFloats floats on one 64-byte line, two halves of eight: the start
  /// (x, y, z of point i, 2 (1 - q_i . q_{i+1}), rotation q_i), then what a fraction f of the
  /// segment adds to it (point i + 1 minus point i, 0, q_{i+1} - q_i), each by the float
  /// operation the kernel makes without the records (a guide's last point: differences 0, its
  /// rotation twice). A segment at f is one fused multiply-add of the halves.
  const float* segment_records = nullptr;
  /// With segment_records, or null: per guide +1 or -1 when every rotation of the guide, times
  /// that sign, lies within 41.4 degrees of a rotation common to the frame, else 0. For two guides
  /// with signs, the sign alignment of SPEC §3 is then the product of their signs at every point
  /// (a proven shortcut, the same bits: deform.cc, fill_rotation_signs).
  const float* rotation_sign = nullptr;
  /// Rest length per guide, and its reciprocal (what a point's parameter is read with).
  const float* length = nullptr;
  const float* inv_length = nullptr;
  /// Per guide its extension; the extension tables (σ, dσ/de pairs) as floats.
  const Extension* extensions = nullptr;
  const float* sigma_table = nullptr;
};

/// One curve: n points, k guides. Point arrays are x, y, z interleaved.
struct Curve {
  const float* arc = nullptr;
  const float* offset = nullptr;
  int n = 0;
  const int* ids = nullptr;
  const float* weights = nullptr;
  int k = 0;
  float* out = nullptr;
  /// The blended guide position per point, or null when not wanted.
  float* blend = nullptr;
  /// When not null, the displaced points go here instead of `out`, as a follow-the-leader
  /// stage (the x, y, z and arc length rows of chain_stage_floats(n)) for ChainFn.
  float* stage = nullptr;
  /// When not null, the segment of each point on each guide (the start of the guide segment
  /// its parameter falls in), as the lookup finds it: guide i's row of padded_points(n)
  /// bytes at segments + i * padded_points(n), every entry a valid segment (rows are padded
  /// with their last point's). The kernel reads them instead of looking the segments up.
  const unsigned char* segments = nullptr;
  /// When not null, the kernel writes the segments it looks up there (same layout, the first
  /// n entries of each row at least; only for guides of at most kMaxTabledSegment + 2 points).
  unsigned char* segments_out = nullptr;
  /// With `segments`, each point's fraction along its segment, clamped to [0, 1] (floats, the
  /// same layout): the kernel reads them instead of computing them. fractions_out: where the
  /// kernel writes the ones it computes, beside segments_out.
  const float* fractions = nullptr;
  float* fractions_out = nullptr;
};

/// Largest segment start a byte of Curve::segments holds.
constexpr int kMaxTabledSegment = 255;

/// Points per row of a curve's workspace and stage: n rounded up to 16, the widest lanes.
constexpr int padded_points(int n) { return (n + 15) / 16 * 16; }
/// Floats of workspace a curve of n points needs (kernel sums, structure of arrays).
constexpr int workspace_floats(int n) { return 24 * padded_points(n); }
/// Floats of a follow-the-leader stage for a curve of n points: rows x, y, z and rest arc
/// length, padded_points(n) floats each. Row entries past n are read but never used.
constexpr int chain_stage_floats(int n) { return 4 * padded_points(n); }

/// Curves a ChainFn runs side by side.
constexpr int kChainLanes = 16;

/// One curve of a follow-the-leader batch.
struct ChainLane {
  /// The displaced points and arc lengths (chain_stage_floats layout).
  const float* stage = nullptr;
  int n = 0;
  /// x, y, z interleaved, n points: the preserved points.
  float* out = nullptr;
};

/// Places point j of lane `lane` when its direction has zero length: `point` holds the previous
/// preserved point on entry and receives the new one.
using ChainFallback = void (*)(void* context, int lane, int j, float* point);

/// Up to kChainLanes curves whose lengths are preserved together (SPEC §5, step 2).
struct ChainBatch {
  ChainLane lanes[kChainLanes];
  int count = 0;
  ChainFallback fallback = nullptr;
  void* context = nullptr;
  /// Whether to measure the worst relative segment length error of the placed points.
  bool stats = false;
};

/// Blends curve c's guides at its points and writes its displaced points to c.out (or the
/// stage); the blended positions and, with motion, the blended guide motion stay in `work`.
using BlendFn = void (*)(const Guides&, const Curve&, float* work, bool rotation, bool motion);
/// The motion of a curve's n points (SPEC §6) from the sums a blend with motion left in `work`
/// and the final positions `out`: in the swing modes v = v_B + w x r and
/// a = a_B + alpha x r + w x (w x r) with r = out - blend, else v_B and a_B. `acceleration`
/// may be null.
using TransportFn = void (*)(const float* work, int n, const float* out, bool swing,
                             float* velocity, float* acceleration);

/// Follow-the-leader from each lane's root: p_j = p_{j-1} + l_j (x_j - p_{j-1}) / |x_j - p_{j-1}|,
/// x the staged points, l the rest segment lengths; writes every lane's points (the root as
/// staged) and returns the worst |segment| / l - 1 over segments with l > 0 (0 without stats).
using ChainFn = float (*)(const ChainBatch& batch);

/// One compiled copy of the kernel.
struct Kernel {
  BlendFn blend = nullptr;
  TransportFn transport = nullptr;
  ChainFn chain = nullptr;
  const char* name = "";
  /// Whether the blend reads Guides::columns when they are given (it works without them).
  bool reads_columns = false;
  /// Whether the blend reads Guides::segment_records when they are given (it works without them).
  bool reads_segment_records = false;
};

/// Orders the calling thread's cache-bypassing stores before its later stores (an sfence).
void fence_streamed();

/// Copies `count` floats to `dst`, its whole 64-byte lines past the caches (they are not read
/// back; no line is read for ownership first): call fence_streamed() before the results are
/// read on another thread.
void stream_floats(const float* src, float* dst, std::size_t count);

/// One float per lane: runs on any CPU.
const Kernel& generic_kernel();
/// Eight floats per lane, or null when not compiled in (non-x86 builds).
const Kernel* avx2_kernel();
/// Sixteen floats per lane (AVX-512F), or null when not compiled in.
const Kernel* avx512_kernel();
/// The kernel deform_groom uses: the widest the CPU runs, AVX-512, AVX2 or generic
/// (HAIR_SIMD=generic, avx2 or avx512 in the environment picks one). All give bit-identical
/// results.
const Kernel& kernel();
/// "avx512", "avx2" or "generic".
const char* kernel_name();
/// Makes kernel() return the named one ("generic", "avx2", "avx512", "auto"); false when it
/// cannot run here.
bool use_kernel(std::string_view name);

}  // namespace hair::blend
