/// \file
/// The per-curve blend and displacement of the untwisted case (SPEC §3, §5) and the motion
/// transport (§6), written once over a lane type (lanes.h) and compiled three times: with one
/// float per lane (copy_generic.cc, any CPU), with eight (AVX2, copy_avx2.cc) and with sixteen
/// (AVX-512F, copy_avx512.cc). All perform the same IEEE operations in the same order on every
/// point, so their results are bit-identical and a run gives the same output on any machine: no
/// approximate reciprocals, and the files are compiled with -ffp-contract=off.
///
/// Layout: block by block per curve. A block of lanes (consecutive points) takes, guide by
/// guide, its segment and fraction (kept in the binding, or looked up in a per-guide table, one
/// step), reads the segment's ends (position and rest u, rotation: 16-byte records; with sixteen
/// lanes a window of the guide's line-aligned rows) or, with eight lanes, each lane's segment
/// record already interpolated at its fraction, and adds them to sums held in registers; then
/// the block is displaced. Only the blended positions and the motion sums, which the transport
/// reads later, go to a small structure-of-arrays workspace. With eight lanes and records the
/// rotation blend turns the loops round (blend_displace_by_guide): guide by guide, every block,
/// the sums in workspace rows. The accumulation order over guides is the capture's order for
/// every point in all of them.
///
/// Only for inclusion by the kernel's compiled copies (copy_*.cc), inside an anonymous
/// namespace: no name here may reach the linker, since the copies are compiled for different
/// instruction sets.
#pragma once

#include "lanes.h"

/// Whether the lane type reads the segment records (Guides::segment_records) with the
/// fractions (Curve::fractions) through lerp_segment_records.
template <typename F>
constexpr bool kLerpsRecords = lanes_of<F> == 8;

/// Floats per point of GuideMotion::packed (three 4-wide vectors).
constexpr int kMotionFloats = 12;

/// The rows of a curve's workspace, `stride` floats apart: the blended position, the rest arc
/// lengths (when there is no stage), from kMotion0 on the blended motion (12 rows with
/// kMotionRows, else 12 floats per point in the order of GuideMotion::packed: v, a, w, alpha),
/// and from kRotation0 on the rotation sums (x, y, z, w) and the reference rotation the guides
/// are sign-aligned with, for the blend that sums guide by guide (blend_displace_by_guide).
enum Sum {
  kSumX,
  kSumY,
  kSumZ,
  kArc,
  kMotion0,
  kRotation0 = kMotion0 + 12,
  kReference0 = kRotation0 + 4,
  kSums = kReference0 + 4
};
static_assert(kSums * hair::blend::padded_points(1) == hair::blend::workspace_floats(1),
              "the workspace holds the rows");

// The motion of one point and guide, 12 floats at a time (a point's record is too wide for the
// lanes to gather it cheaply; read whole, it needs no shuffles). acc = (first ? 0 : acc) + w m
// with m = a + f (b - a) between the segment's two records, or m = t0 + dx t1 + dy t2 + dz t3
// carried from the tip, each product added with one rounding: per float the same operations
// in every lane type.

inline void motion_lerp(float* acc, const float* a, float f, float w, bool first, F1) {
  for (int v = 0; v < kMotionFloats; ++v) {
    const float m = __builtin_fmaf(f, a[kMotionFloats + v] - a[v], a[v]);
    acc[v] = __builtin_fmaf(w, m, first ? 0.0f : acc[v]);
  }
}

inline void motion_carry(float* acc, const float* t, float dx, float dy, float dz, float w,
                         bool first, F1) {
  for (int v = 0; v < kMotionFloats; ++v) {
    const float m = __builtin_fmaf(
        dz, t[36 + v], __builtin_fmaf(dy, t[24 + v], __builtin_fmaf(dx, t[12 + v], t[v])));
    acc[v] = __builtin_fmaf(w, m, first ? 0.0f : acc[v]);
  }
}

/// motion_lerp from a motion record (Guides::motion_records: the start and the difference
/// already taken, by the same subtraction); for the lane types that read the records.
template <typename F>
void motion_lerp_record(float*, const float*, float, float, bool, F) {
  static_assert(!kLerpsRecords<F>,
                "a lane type that reads the records needs its own motion_lerp_record");
}

#if defined(__AVX2__)
inline void motion_lerp_record(float* acc, const float* record, float f, float w, bool first, F8) {
  const __m256 f8 = _mm256_set1_ps(f), w8 = _mm256_set1_ps(w);
  const __m128 f4 = _mm_set1_ps(f), w4 = _mm_set1_ps(w);
  const __m256 m0 = _mm256_fmadd_ps(f8, _mm256_load_ps(record + 8), _mm256_load_ps(record));
  const __m128 m1 = _mm_fmadd_ps(f4, _mm_load_ps(record + 20), _mm_load_ps(record + 16));
  const __m256 s0 = first ? _mm256_setzero_ps() : _mm256_loadu_ps(acc);
  const __m128 s1 = first ? _mm_setzero_ps() : _mm_loadu_ps(acc + 8);
  _mm256_storeu_ps(acc, _mm256_fmadd_ps(w8, m0, s0));
  _mm_storeu_ps(acc + 8, _mm_fmadd_ps(w4, m1, s1));
}

inline void motion_lerp(float* acc, const float* a, float f, float w, bool first, F8) {
  const __m256 f8 = _mm256_set1_ps(f), w8 = _mm256_set1_ps(w);
  const __m128 f4 = _mm_set1_ps(f), w4 = _mm_set1_ps(w);
  const __m256 a0 = _mm256_loadu_ps(a), b0 = _mm256_loadu_ps(a + kMotionFloats);
  const __m128 a1 = _mm_loadu_ps(a + 8), b1 = _mm_loadu_ps(a + kMotionFloats + 8);
  const __m256 m0 = _mm256_fmadd_ps(f8, _mm256_sub_ps(b0, a0), a0);
  const __m128 m1 = _mm_fmadd_ps(f4, _mm_sub_ps(b1, a1), a1);
  const __m256 s0 = first ? _mm256_setzero_ps() : _mm256_loadu_ps(acc);
  const __m128 s1 = first ? _mm_setzero_ps() : _mm_loadu_ps(acc + 8);
  _mm256_storeu_ps(acc, _mm256_fmadd_ps(w8, m0, s0));
  _mm_storeu_ps(acc + 8, _mm_fmadd_ps(w4, m1, s1));
}

inline void motion_carry(float* acc, const float* t, float dx, float dy, float dz, float w,
                         bool first, F8) {
  const __m256 x8 = _mm256_set1_ps(dx), y8 = _mm256_set1_ps(dy), z8 = _mm256_set1_ps(dz),
               w8 = _mm256_set1_ps(w);
  const __m128 x4 = _mm_set1_ps(dx), y4 = _mm_set1_ps(dy), z4 = _mm_set1_ps(dz),
               w4 = _mm_set1_ps(w);
  const __m256 m0 = _mm256_fmadd_ps(
      z8, _mm256_loadu_ps(t + 36),
      _mm256_fmadd_ps(y8, _mm256_loadu_ps(t + 24),
                      _mm256_fmadd_ps(x8, _mm256_loadu_ps(t + 12), _mm256_loadu_ps(t))));
  const __m128 m1 =
      _mm_fmadd_ps(z4, _mm_loadu_ps(t + 44),
                   _mm_fmadd_ps(y4, _mm_loadu_ps(t + 32),
                                _mm_fmadd_ps(x4, _mm_loadu_ps(t + 20), _mm_loadu_ps(t + 8))));
  const __m256 s0 = first ? _mm256_setzero_ps() : _mm256_loadu_ps(acc);
  const __m128 s1 = first ? _mm_setzero_ps() : _mm_loadu_ps(acc + 8);
  _mm256_storeu_ps(acc, _mm256_fmadd_ps(w8, m0, s0));
  _mm_storeu_ps(acc + 8, _mm_fmadd_ps(w4, m1, s1));
}
#endif

#if defined(__AVX512F__)
// With sixteen lanes as with eight: a masked store of the sums followed by a masked load of
// them for the next guide stalls (the load cannot be forwarded from the store).
inline void motion_lerp(float* acc, const float* a, float f, float w, bool first, F16) {
  motion_lerp(acc, a, f, w, first, F8{});
}
inline void motion_carry(float* acc, const float* t, float dx, float dy, float dz, float w,
                         bool first, F16) {
  motion_carry(acc, t, dx, dy, dz, w, first, F8{});
}
#endif

/// The table entries (σ, dσ/de) m and m + 1 of an extension per lane, m < table_size - 1.
template <typename F>
[[gnu::always_inline]] inline void load_sigma_pairs(const hair::blend::Extension& ext,
                                                    const float* table, IntOf<F> m, F& ax, F& ay,
                                                    F& bx, F& by) {
  // The two entries are four consecutive floats: a record per lane, as the segment ends.
  alignas(64) int index[lanes_of<F>];
  store_int(index, m + m + splat_int(2 * ext.table_offset, F{}));
  load4(table, index, ax, ay, bx, by);
}

template <typename F>
[[gnu::always_inline]] inline void sigma_pairs(const hair::blend::Extension& ext,
                                               const float* table, IntOf<F> m, F& ax, F& ay, F& bx,
                                               F& by) {
  load_sigma_pairs(ext, table, m, ax, ay, bx, by);
}

#if defined(__AVX512F__)
/// With sixteen lanes and at most 17 entries: picked from the table in registers (masked loads
/// read nothing past its end).
template <>
[[gnu::always_inline]] inline void sigma_pairs<F16>(const hair::blend::Extension& ext,
                                                    const float* table, I16 m, F16& ax, F16& ay,
                                                    F16& bx, F16& by) {
  if (ext.table_size > 17) {
    load_sigma_pairs(ext, table, m, ax, ay, bx, by);
    return;
  }
  const float* pairs = table + 2 * ext.table_offset;
  const int floats = 2 * ext.table_size;
  const __m512 a_low = _mm512_maskz_loadu_ps(first_lanes(floats), pairs);
  const __m512 a_high = _mm512_maskz_loadu_ps(first_lanes(floats - 16), pairs + 16);
  const __m512 b_low = _mm512_maskz_loadu_ps(first_lanes(floats - 2), pairs + 2);
  const __m512 b_high = _mm512_maskz_loadu_ps(first_lanes(floats - 18), pairs + 18);
  const __m512i sigma_at = _mm512_add_epi32(m.v, m.v);
  const __m512i rate_at = _mm512_add_epi32(sigma_at, _mm512_set1_epi32(1));
  ax = {_mm512_permutex2var_ps(a_low, sigma_at, a_high)};
  ay = {_mm512_permutex2var_ps(a_low, rate_at, a_high)};
  bx = {_mm512_permutex2var_ps(b_low, sigma_at, b_high)};
  by = {_mm512_permutex2var_ps(b_low, rate_at, b_high)};
}
#endif

/// σ of an extension at arc lengths e >= 0 past the tip: hair::extension_sigma per lane (with
/// the table's position x = e / step taken as e times 1 / step, and fused multiply-adds).
template <typename F>
[[gnu::always_inline]] inline F extension_sigma(const hair::blend::Extension& ext,
                                                const float* table, F e) {
  using I = IntOf<F>;
  using M = MaskOf<F>;
  if (ext.table_size == 0) return e;
  const int last = ext.table_size - 1;
  // Past the table (no captured curve reads there): continue at the end's rate.
  const float* end = table + 2 * (ext.table_offset + last);
  const F beyond =
      mul_add(e - splat(float(last) * ext.step, F{}), splat(end[1], F{}), splat(end[0], F{}));
  if (last == 0) return beyond;
  const F step = splat(ext.step, F{});
  const F x = e * splat(ext.inv_step, F{});
  const M inside = less(x, splat(float(last), F{}));
  // Cubic Hermite in e with the exact derivative dσ/de = 1 / |x'(σ)| (lanes past the table
  // read its last interval, and are replaced below).
  const I m = truncate(min_lanes(max_lanes(x, splat(0.0f, F{})), splat(float(last - 1), F{})));
  const F t = x - to_float(m);
  F ax, ay, bx, by;
  sigma_pairs<F>(ext, table, m, ax, ay, bx, by);
  const F t2 = t * t, t3 = t2 * t;
  const F two = splat(2.0f, F{}), three = splat(3.0f, F{});
  // The four Hermite basis functions, then their sum against the ends and rates.
  const F h00 = mul_add(two, t3, splat(1.0f, F{}) - three * t2);
  const F h10 = (t3 - mul_sub(two, t2, t)) * step;
  const F h01 = mul_sub(three, t2, two * t3);
  const F h11 = (t3 - t2) * step;
  const F hermite = mul_add(h11, by, mul_add(h01, bx, mul_add(h10, ay, h00 * ax)));
  return select(inside, hermite, beyond);
}

/// Each lane's guide segment [a, a + 1]: the start's position and rest u, the end's position
/// minus the start's, the rotations of both ends (qa, qb, when read) and the segment's 1 / du.
template <typename F>
struct SegmentEnds {
  /// a: the start's x, y, z and rest u; d: the end's x, y, z minus the start's.
  F a[4], d[3], qa[4], qb[4], inv_du;
  /// When the ends were picked from a window of the guide's columns: its first point (else
  /// -1) and each lane's segment ends within it.
  int window = -1;
  IntOf<F> at, next;
};

/// SegmentEnds of the guide whose points start at `start`, lanes of a 16-byte record each.
template <bool kRotation, typename F>
[[gnu::always_inline]] inline void gather_segment_ends(const hair::blend::Guides& g, int start,
                                                       IntOf<F> a, SegmentEnds<F>& e) {
  alignas(64) int index[lanes_of<F>];
  store_int(index, (a + a) + (a + a));
  const float* points = g.points + 4 * start;
  load4(points, index, e.a[0], e.a[1], e.a[2], e.a[3]);
  F bx, by, bz, bu;
  load4(points + 4, index, bx, by, bz, bu);
  e.d[0] = bx - e.a[0];
  e.d[1] = by - e.a[1];
  e.d[2] = bz - e.a[2];
  e.inv_du = pick_beside_records(g.inv_du + start, index, F{});
  if constexpr (kRotation) {
    const float* rotations = g.rotations + 4 * start;
    load4(rotations, index, e.qa[0], e.qa[1], e.qa[2], e.qa[3]);
    load4(rotations + 4, index, e.qb[0], e.qb[1], e.qb[2], e.qb[3]);
  }
}

template <bool kRotation, typename F>
[[gnu::always_inline]] inline void read_segment_ends(const hair::blend::Guides& g, int /*gid*/,
                                                     int start, int /*last*/, IntOf<F> a,
                                                     SegmentEnds<F>& e, F) {
  gather_segment_ends<kRotation>(g, start, a, e);
}

template <bool kRotation, typename F>
void lerp_segment_records(const float*, const unsigned char*, const float*, F (&)[3], F (&)[4],
                          F&) {
  static_assert(!kLerpsRecords<F>,
                "a lane type that reads the records needs its own lerp_segment_records");
}

#if defined(__AVX2__)
/// With eight lanes, segment records and fractions: each lane's segment at its fraction as one
/// fused multiply-add of its record's halves, still a record per lane (position, 2 (1 - qa.qb),
/// rotation), and a single 8 x 8 transpose brings the eight records into lanes — instead of
/// transposing both halves first and interpolating in lanes. Per lane and value the same
/// operation as there (start + f difference, rounded once), so the same bits.
template <bool kRotation>
[[gnu::always_inline]] inline void lerp_segment_records(const float* records,
                                                        const unsigned char* segment,
                                                        const float* fraction, F8 (&p)[3],
                                                        F8 (&q)[4], F8& ends2) {
  constexpr int kFloats = hair::blend::kSegmentRecordFloats;
  // The eight segment bytes in one load: the positions-only copy has more loads than
  // arithmetic.
  std::uint64_t bytes;
  __builtin_memcpy(&bytes, segment, sizeof bytes);
  const auto record_of = [&](int l) {
    return records + kFloats * static_cast<int>(bytes >> (8 * l) & 0xFF);
  };
  if constexpr (kRotation) {
    __m256 r[8];
    for (int l = 0; l < 8; ++l) {
      const float* record = record_of(l);
      r[l] = _mm256_fmadd_ps(_mm256_broadcast_ss(fraction + l), _mm256_load_ps(record + 8),
                             _mm256_load_ps(record));
    }
    transpose8(r);
    for (int k = 0; k < 3; ++k) p[k] = {r[k]};
    ends2 = {r[3]};
    for (int k = 0; k < 4; ++k) q[k] = {r[4 + k]};
  } else {
    // Positions only: the records' first and third quarters, lanes l and l + 4 in the halves of
    // one register (its fraction picked from the row in the register, not loaded again), then
    // a 4 x 4 transpose within the halves.
    const __m256 row = _mm256_loadu_ps(fraction);
    __m256 t[4];
    const auto pair = [&](int l, int offset) {
      return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(record_of(l) + offset)),
                                  _mm_load_ps(record_of(l + 4) + offset), 1);
    };
    t[0] = _mm256_fmadd_ps(_mm256_permute_ps(row, 0x00), pair(0, 8), pair(0, 0));
    t[1] = _mm256_fmadd_ps(_mm256_permute_ps(row, 0x55), pair(1, 8), pair(1, 0));
    t[2] = _mm256_fmadd_ps(_mm256_permute_ps(row, 0xAA), pair(2, 8), pair(2, 0));
    t[3] = _mm256_fmadd_ps(_mm256_permute_ps(row, 0xFF), pair(3, 8), pair(3, 0));
    const __m256 lo01 = _mm256_unpacklo_ps(t[0], t[1]);
    const __m256 hi01 = _mm256_unpackhi_ps(t[0], t[1]);
    const __m256 lo23 = _mm256_unpacklo_ps(t[2], t[3]);
    const __m256 hi23 = _mm256_unpackhi_ps(t[2], t[3]);
    p[0] = {_mm256_shuffle_ps(lo01, lo23, _MM_SHUFFLE(1, 0, 1, 0))};
    p[1] = {_mm256_shuffle_ps(lo01, lo23, _MM_SHUFFLE(3, 2, 3, 2))};
    p[2] = {_mm256_shuffle_ps(hi01, hi23, _MM_SHUFFLE(1, 0, 1, 0))};
  }
}
#endif

#if defined(__AVX512F__)
/// With sixteen lanes the segments of a block mostly lie within 32 points of the guide: the
/// ends are then picked from a window of the guide's columns (Guides::columns) by two-register
/// permutations, two loads and two permutations per value instead of a lane's record each.
template <bool kRotation>
[[gnu::always_inline]] inline void read_segment_ends(const hair::blend::Guides& g, int gid,
                                                     int start, int last, I16 a,
                                                     SegmentEnds<F16>& e, F16) {
  if (g.columns != nullptr) {
    // The window starts on the vector that holds lane 0's segment (so its loads do not span
    // cache lines); if the block's segments reach past it, at lane 0's segment or 32 points
    // before the guide's end.
    const int first = _mm_cvtsi128_si32(_mm512_castsi512_si128(a.v));
    const __m512i within = _mm512_set1_epi32(31);
    int window = first & ~15;
    __m512i at = _mm512_sub_epi32(a.v, _mm512_set1_epi32(window));
    __mmask16 fits = _mm512_cmplt_epu32_mask(at, within);
    if (fits != 0xFFFF) {
      window = first < last + 1 - 32 ? first : (last + 1 - 32 > 0 ? last + 1 - 32 : 0);
      at = _mm512_sub_epi32(a.v, _mm512_set1_epi32(window));
      fits = _mm512_cmplt_epu32_mask(at, within);
    }
    if (fits == 0xFFFF) {
      const __m512i next = _mm512_add_epi32(at, _mm512_set1_epi32(1));
      // (Floats past the guide's last point are padding or the next guide's: never picked.)
      const float* column = g.columns + g.column_offsets[gid] + window;
      const int row = hair::blend::padded_points(last + 1);
      const auto pick = [&](int k, F16& at_a, F16* at_b) {
        const __m512 low = _mm512_loadu_ps(column + k * row);
        const __m512 high = _mm512_loadu_ps(column + k * row + 16);
        at_a = {_mm512_permutex2var_ps(low, at, high)};
        if (at_b != nullptr) *at_b = {_mm512_permutex2var_ps(low, next, high)};
      };
      for (int k = 0; k < 4; ++k) {
        F16 b;
        pick(hair::blend::kColumnX + k, e.a[k], k < 3 ? &b : nullptr);
        if (k < 3) e.d[k] = b - e.a[k];
      }
      pick(hair::blend::kColumnInvDu, e.inv_du, nullptr);
      e.window = window;
      e.at = {at};
      e.next = {next};
      if constexpr (kRotation) {
        for (int k = 0; k < 4; ++k) pick(hair::blend::kColumnQx + k, e.qa[k], &e.qb[k]);
      }
      return;
    }
  }
  gather_segment_ends<kRotation>(g, start, a, e);
}
#endif

/// Whether the blend leaves the motion sums as 12 rows (structure of arrays, kMotion0 on) instead
/// of 12 floats per point; its kernel's transport reads them so.
template <typename F>
constexpr bool kMotionRows = lanes_of<F> == 16;

template <typename F>
void blend_motion_rows(const hair::blend::Guides&, int, int, int, const SegmentEnds<F>&, IntOf<F>,
                       F, int, F, F, F, float, F*) {
  static_assert(!kMotionRows<F>, "a lane type with motion rows needs its own blend_motion_rows");
}

#if defined(__AVX512F__)
/// The motion of one guide at a block of sixteen points, added to the block's sums `acc` (12
/// registers, one per packed float): per lane the same operations as motion_lerp (between the
/// segment's records) and motion_carry (at and past the tip), picked from the window of the
/// guide's motion columns when the positions were. Inlined: a call would save and restore every
/// live register of the block's sums (all are caller-saved).
[[gnu::always_inline]] inline void blend_motion_rows(const hair::blend::Guides& g, int gid,
                                                     int start, int last, const SegmentEnds<F16>& e,
                                                     I16 a, F16 f, int tip_lanes, F16 dx, F16 dy,
                                                     F16 dz, float w, F16* acc) {
  const float* tl = g.tip_linear + 48 * gid;
  const F16 weight = splat(w, F16{});
  const M16 tip = {static_cast<__mmask16>(tip_lanes)};
  const auto carried = [&](int k) {
    return mul_add(dz, splat(tl[36 + k], F16{}),
                   mul_add(dy, splat(tl[24 + k], F16{}),
                           mul_add(dx, splat(tl[12 + k], F16{}), splat(tl[k], F16{}))));
  };
  if (last == 0 || tip_lanes == 0xFFFF) {
    for (int k = 0; k < kMotionFloats; ++k) acc[k] = mul_add(weight, carried(k), acc[k]);
    return;
  }
  if (e.window >= 0 && g.motion_columns) {
    const int row = hair::blend::padded_points(last + 1);
    const float* column =
        g.columns + g.column_offsets[gid] + hair::blend::kColumns * row + e.window;
    for (int k = 0; k < kMotionFloats; ++k) {
      const __m512 low = _mm512_loadu_ps(column + k * row);
      const __m512 high = _mm512_loadu_ps(column + k * row + 16);
      const F16 ma = {_mm512_permutex2var_ps(low, e.at.v, high)};
      const F16 mb = {_mm512_permutex2var_ps(low, e.next.v, high)};
      const F16 m = mul_add(f, mb - ma, ma);
      acc[k] = mul_add(weight, tip_lanes == 0 ? m : select(tip, carried(k), m), acc[k]);
    }
    return;
  }
  // The segments span more than a window: record by record, lane by lane (the sums through
  // memory; the first guide adds to zeros as the one-lane kernel's first does).
  alignas(64) int segment[16];
  alignas(64) float lane_f[16], lane_dx[16], lane_dy[16], lane_dz[16];
  alignas(64) float sums[kMotionFloats][16];
  store_int(segment, a);
  store(lane_f, f);
  store(lane_dx, dx);
  store(lane_dy, dy);
  store(lane_dz, dz);
  for (int k = 0; k < kMotionFloats; ++k) store(sums[k], acc[k]);
  const float* records = g.motion + kMotionFloats * start;
  for (int l = 0; l < 16; ++l) {
    float lane_acc[kMotionFloats];
    for (int k = 0; k < kMotionFloats; ++k) lane_acc[k] = sums[k][l];
    if ((tip_lanes >> l & 1) != 0) {
      motion_carry(lane_acc, tl, lane_dx[l], lane_dy[l], lane_dz[l], w, false, F1{});
    } else {
      motion_lerp(lane_acc, records + kMotionFloats * segment[l], lane_f[l], w, false, F1{});
    }
    for (int k = 0; k < kMotionFloats; ++k) sums[k][l] = lane_acc[k];
  }
  for (int k = 0; k < kMotionFloats; ++k) acc[k] = load(sums[k], F16{});
}
#endif

/// The curve's arc lengths as a row of `end` floats (the entries past its last point repeat it).
template <typename F>
[[gnu::always_inline]] inline void fill_arc_row(const hair::blend::Curve& c, int end, float* row) {
  constexpr int L = lanes_of<F>;
  int j = 0;
  for (; j + L <= c.n; j += L) store(row + j, load(c.arc + j, F{}));
  for (; j < end; ++j) row[j] = c.arc[j < c.n ? j : c.n - 1];
}

/// 1 / |q| for each lane's rotation interpolated at fraction f between unit ends with
/// ends2 = 2 (1 - qa.qb): |q|^2 = 1 - x, x = f (1 - f) ends2; 1 / sqrt(1 - x) by its series when x
/// is small (error 5x^3/16 < 4e-8 for x < 0.005), else the square root.
template <typename F>
[[gnu::always_inline]] inline F interpolated_inverse_norm(F f, F ends2) {
  const F one = splat(1.0f, F{});
  const F x = f * (one - f) * ends2;
  const F series = mul_add(x, mul_add(splat(0.375f, F{}), x, splat(0.5f, F{})), one);
  const MaskOf<F> small = less(x, splat(0.005f, F{}));
  // (Mostly every lane is small: the square root and division are then skipped.)
  return lane_bits(!small) == 0 ? series : select(small, series, one / sqrt_lanes(one - x));
}

/// At and past the tip (u >= 1, the lanes of `tip`) of guide `gid`, whose last point is `t` and
/// last rotation `tq`: the tip's rotation (scale 1), and the tip or, past it, its extension
/// (SPEC §3). The tip's position goes to tx, ty, tz (the motion is carried rigidly from it).
template <typename F>
[[gnu::always_inline]] inline void read_at_tip(const hair::blend::Guides& g, int gid,
                                               const float* t, const float* tq, F u, MaskOf<F> tip,
                                               F& px, F& py, F& pz, F& qx, F& qy, F& qz, F& qw,
                                               F& qs, F& tx, F& ty, F& tz) {
  const F one = splat(1.0f, F{});
  tx = splat(t[0], F{});
  ty = splat(t[1], F{});
  tz = splat(t[2], F{});
  F ex = tx, ey = ty, ez = tz;
  const MaskOf<F> past = less(one, u);
  if (lane_bits(past) != 0) {
    const hair::blend::Extension& x = g.extensions[gid];
    const F sigma = extension_sigma(x, g.sigma_table, (u - one) * splat(x.length, F{}));
    const F sigma2 = sigma * sigma;
    ex = mul_add(splat(x.c[0], F{}), sigma2, mul_add(splat(x.b[0], F{}), sigma, tx));
    ey = mul_add(splat(x.c[1], F{}), sigma2, mul_add(splat(x.b[1], F{}), sigma, ty));
    ez = mul_add(splat(x.c[2], F{}), sigma2, mul_add(splat(x.b[2], F{}), sigma, tz));
  }
  px = select(tip, select(past, ex, tx), px);
  py = select(tip, select(past, ey, ty), py);
  pz = select(tip, select(past, ez, tz), pz);
  qx = select(tip, splat(tq[0], F{}), qx);
  qy = select(tip, splat(tq[1], F{}), qy);
  qz = select(tip, splat(tq[2], F{}), qz);
  qw = select(tip, splat(tq[3], F{}), qw);
  qs = select(tip, one, qs);
}

/// Moves the block of lanes at point j: out = blend s + offset, the offset rotated by r / |r|
/// when kRotation (o + (2 / |r|^2) (w (v x o) + v x (v x o)), v the vector part), into the
/// curve's stage or its output; the blend itself to c.blend when wanted.
template <bool kRotation, typename F>
[[gnu::always_inline]] inline void displace_block(const hair::blend::Curve& c, int j, F sx, F sy,
                                                  F sz, F rx, F ry, F rz, F rw) {
  constexpr int L = lanes_of<F>;
  const int stride = hair::blend::padded_points(c.n);
  const int count = c.n - j < L ? c.n - j : L;
  F ox, oy, oz;
  load_xyz(c.offset, j, count, ox, oy, oz);
  F dx = ox, dy = oy, dz = oz;
  if constexpr (kRotation) {
    const F scale = splat(2.0f, F{}) / mul_add(rw, rw, mul_add(rz, rz, mul_add(ry, ry, rx * rx)));
    const F tx = scale * mul_sub(ry, oz, rz * oy);
    const F ty = scale * mul_sub(rz, ox, rx * oz);
    const F tz = scale * mul_sub(rx, oy, ry * ox);
    dx = mul_add(rw, tx, ox) + mul_sub(ry, tz, rz * ty);
    dy = mul_add(rw, ty, oy) + mul_sub(rz, tx, rx * tz);
    dz = mul_add(rw, tz, oz) + mul_sub(rx, ty, ry * tx);
  }
  if (c.stage != nullptr) {
    store(c.stage + j, sx + dx);
    store(c.stage + stride + j, sy + dy);
    store(c.stage + 2 * stride + j, sz + dz);
  } else {
    store_xyz(c.out, j, count, sx + dx, sy + dy, sz + dz);
  }
  if (c.blend != nullptr) store_xyz(c.blend, j, count, sx, sy, sz);
}

/// Blends the curve's guides at its points and moves the points: out = blend + offset, the
/// offset rotated by the normalised blended rotation when kRotation. With kMotion also the
/// blended packed motion (velocity, acceleration, angular velocity and acceleration).
///
/// Block by block: all of a block's guides are summed in registers, then the block is moved,
/// so only what outlives the call (the blended positions, the motion) goes to the workspace.
///
/// kLerp (positions only): the segments, fractions and segment records (and with kMotion the
/// motion records) are all given and the lane type reads the records (kLerpsRecords). A copy
/// of its own, so that neither path's registers crowd the other's. The rotation blend from
/// records is blend_displace_by_guide.
template <typename F, bool kRotation, bool kMotion, bool kLerp>
void blend_displace_lanes(const hair::blend::Guides& g, const hair::blend::Curve& c, float* work) {
  using I = IntOf<F>;
  using M = MaskOf<F>;
  constexpr int L = lanes_of<F>;
  const F zero = splat(0.0f, F{});
  const F one = splat(1.0f, F{});
  const int n = c.n;
  // Rows of the sums are padded_points(n) apart whatever the lane count (the transport of
  // another lane width reads them); the blocks cover the first `end` of them.
  const int stride = hair::blend::padded_points(n);
  const int end = (n + L - 1) / L * L;
  float* const blend_rows = work + kSumX * stride;
  float* const motion_sums = work + kMotion0 * stride;
  // A curve without guides has zero sums.
  if (kMotion && c.k == 0) {
    for (int j = 0; j < kMotionFloats * stride; ++j) motion_sums[j] = 0.0f;
  }
  // The arc lengths: a row of the workspace, or of the stage when the chain reads them next.
  float* const arc_row = c.stage != nullptr ? c.stage + 3 * stride : work + kArc * stride;
  fill_arc_row<F>(c, end, arc_row);

  alignas(64) int index[L];
  for (int j = 0; j < end; j += L) {
    const F arc = load(arc_row + j, F{});
    // The sums over the guides, in the capture's order; the first guide's rotation is the
    // reference the others are sign-aligned with.
    F sx = zero, sy = zero, sz = zero;
    F rx = zero, ry = zero, rz = zero, rw = zero;
    F ref_x = zero, ref_y = zero, ref_z = zero, ref_w = zero;
    // With motion rows, the block's motion sums (in registers while the guides are added).
    F motion_acc[kMotionRows<F> ? kMotionFloats : 1];
    if constexpr (kMotion && kMotionRows<F>) {
      for (F& m : motion_acc) m = zero;
    }
    for (int i = 0; i < c.k; ++i) {
      const int gid = c.ids[i];
      const int start = g.offsets[gid];
      const int last = g.offsets[gid + 1] - start - 1;
      const float* points = g.points + 4 * start;
      const float* rotations = g.rotations + 4 * start;
      const float w = c.weights[i];
      const F weight = splat(w, F{});
      const F u = arc * splat(g.inv_length[gid], F{});
      F px = zero, py = zero, pz = zero, qx = zero, qy = zero, qz = zero, qw = zero, qs = one;
      // Per lane for the motion: the fraction along the segment, the offset from the tip.
      alignas(64) float lane_f[L], lane_dx[L], lane_dy[L], lane_dz[L];
      int tip_lanes = (1 << L) - 1;
      SegmentEnds<F> e;
      I a = splat_int(0, F{});
      F f = zero, tip_dx = zero, tip_dy = zero, tip_dz = zero;
      if (last > 0) {
        tip_lanes = lane_bits(!less(u, one));
        // The segment and the fraction along it: kept in the binding (the same every frame), or
        // looked up in the guide's table, one step at most; a guide flagged to walk goes forward
        // while the next point's u is still <= u (never onto the tip, which the u >= 1 lanes
        // reach as tip lanes).
        const unsigned char* segment_row =
            c.segments != nullptr ? c.segments + i * stride + j : nullptr;
        const float* fraction_row = segment_row != nullptr && c.fractions != nullptr
                                        ? c.fractions + i * stride + j
                                        : nullptr;
        // 2 (1 - qa.qb) of each lane's segment.
        F ends2 = zero;
        if constexpr (kLerp) {
          static_assert(kLerpsRecords<F> && !kRotation,
                        "the rotation blend from records is blend_displace_by_guide");
          F p[3], q[4];
          lerp_segment_records<false>(g.segment_records + hair::blend::kSegmentRecordFloats * start,
                                      segment_row, fraction_row, p, q, ends2);
          f = load(fraction_row, F{});
          px = p[0];
          py = p[1];
          pz = p[2];
        } else {
          if (segment_row != nullptr) {
            a = load_bytes(segment_row, F{});
          } else {
            const int* lut = g.lut + g.lut_offsets[gid];
            const float* lut_next = g.lut_next + g.lut_offsets[gid];
            const float bins = static_cast<float>(g.lut_offsets[gid + 1] - g.lut_offsets[gid]);
            const I bin = truncate(min_lanes(u * splat(bins, F{}), splat(bins - 1.0f, F{})));
            a = gather_int(lut, bin);
            if (g.walk[gid] == 0) {
              a = step_where(a, greater_equal(u, gather(lut_next, bin)));
            } else {
              const float* guide_u = g.u + start;
              const I last_index = splat_int(last, F{});
              for (;;) {
                const I next = a + splat_int(1, F{});
                const auto step =
                    greater_equal(u, gather(guide_u, next)) & less_int(next, last_index);
                if (lane_bits(step) == 0) break;
                a = step_where(a, step);
              }
            }
          }
          read_segment_ends<kRotation>(g, gid, start, last, a, e, F{});
          f = fraction_row != nullptr ? load(fraction_row, F{})
                                      : min_lanes(max_lanes((u - e.a[3]) * e.inv_du, zero), one);
          if (c.segments_out != nullptr) {
            store_int(index, a);
            for (int l = 0; l < L; ++l)
              c.segments_out[i * stride + j + l] = static_cast<unsigned char>(index[l]);
            if (c.fractions_out != nullptr) store(c.fractions_out + i * stride + j, f);
          }
          px = mul_add(f, e.d[0], e.a[0]);
          py = mul_add(f, e.d[1], e.a[1]);
          pz = mul_add(f, e.d[2], e.a[2]);
          if constexpr (kRotation) {
            const F ax = e.qa[0], ay = e.qa[1], az = e.qa[2], aw = e.qa[3];
            const F bx = e.qb[0], by = e.qb[1], bz = e.qb[2], bw = e.qb[3];
            ends2 = splat(2.0f, F{}) *
                    (one - mul_add(aw, bw, mul_add(az, bz, mul_add(ay, by, ax * bx))));
            qx = mul_add(f, bx - ax, ax);
            qy = mul_add(f, by - ay, ay);
            qz = mul_add(f, bz - az, az);
            qw = mul_add(f, bw - aw, aw);
          }
        }
        if constexpr (kRotation) qs = interpolated_inverse_norm(f, ends2);
        if constexpr (kMotion && !kMotionRows<F>) {
          // Each lane's motion: kMotionRecordFloats per motion record, 12 floats per packed point.
          if constexpr (kLerp) {
            for (int l = 0; l < L; ++l)
              index[l] = hair::blend::kMotionRecordFloats * segment_row[l];
          } else {
            const I a4 = (a + a) + (a + a);
            store_int(index, (a4 + a4) + a4);
          }
          store(lane_f, f);
        }
      }
      if (tip_lanes != 0) {
        // At and past the tip (u >= 1): the tip's rotation, the tip or its extension (SPEC §3),
        // and the tip's motion carried rigidly to the point.
        const M tip = last > 0 ? !less(u, one) : greater_equal(u, u);
        F tx, ty, tz;
        read_at_tip(g, gid, points + 4 * last, rotations + 4 * last, u, tip, px, py, pz, qx, qy, qz,
                    qw, qs, tx, ty, tz);
        if constexpr (kMotion) {
          tip_dx = px - tx;
          tip_dy = py - ty;
          tip_dz = pz - tz;
          if constexpr (!kMotionRows<F>) {
            store(lane_dx, tip_dx);
            store(lane_dy, tip_dy);
            store(lane_dz, tip_dz);
          }
        }
      }
      sx = mul_add(weight, px, sx);
      sy = mul_add(weight, py, sy);
      sz = mul_add(weight, pz, sz);
      if constexpr (kRotation) {
        // Sign-aligned with the first (highest-weight) guide's rotation.
        F wq = weight * qs;
        if (i == 0) {
          ref_x = qx;
          ref_y = qy;
          ref_z = qz;
          ref_w = qw;
        } else {
          const F dot = mul_add(qw, ref_w, mul_add(qz, ref_z, mul_add(qy, ref_y, qx * ref_x)));
          wq = select(less(dot, zero), negate(wq), wq);
        }
        rx = mul_add(wq, qx, rx);
        ry = mul_add(wq, qy, ry);
        rz = mul_add(wq, qz, rz);
        rw = mul_add(wq, qw, rw);
      }
      const bool first = i == 0;
      if constexpr (kMotion && kMotionRows<F>) {
        blend_motion_rows(g, gid, start, last, e, a, f, tip_lanes, tip_dx, tip_dy, tip_dz, w,
                          motion_acc);
      } else if constexpr (kMotion) {
        float* acc = motion_sums + kMotionFloats * j;
        // Lane l's motion between its segment's ends: from the motion records with kLerp.
        const auto lerp = [&](int l) {
          if constexpr (kLerp) {
            motion_lerp_record(
                acc + kMotionFloats * l,
                g.motion_records + hair::blend::kMotionRecordFloats * start + index[l], lane_f[l],
                w, first, F{});
          } else {
            motion_lerp(acc + kMotionFloats * l, g.motion + kMotionFloats * start + index[l],
                        lane_f[l], w, first, F{});
          }
        };
        if (tip_lanes == 0) {
          for (int l = 0; l < L; ++l) lerp(l);
        } else {
          const float* tl = g.tip_linear + 48 * gid;
          for (int l = 0; l < L; ++l) {
            if ((tip_lanes >> l & 1) != 0) {
              motion_carry(acc + kMotionFloats * l, tl, lane_dx[l], lane_dy[l], lane_dz[l], w,
                           first, F{});
            } else {
              lerp(l);
            }
          }
        }
      }
    }
    if constexpr (kMotion && kMotionRows<F>) {
      for (int k = 0; k < kMotionFloats; ++k) store(motion_sums + k * stride + j, motion_acc[k]);
    }
    // The blended positions stay in the workspace (the transport reads them).
    store(blend_rows + j, sx);
    store(blend_rows + stride + j, sy);
    store(blend_rows + 2 * stride + j, sz);

    // The displacement: out = blend + offset (rotated by r / |r| in the swing modes).
    displace_block<kRotation>(c, j, sx, sy, sz, rx, ry, rz, rw);
  }
}

/// blend_displace_lanes<F, true, kMotion, true> summed guide by guide: for each of the curve's
/// guides in the capture's order, every block of the curve, with the sums in rows of the
/// workspace (kSumX, kRotation0, and the first guide's rotation in kReference0); then the
/// blocks are displaced. Per point the same operations in the same order, so the same bits, but
/// a guide's setup (its points, weight, tip, extension) is made once per curve instead of once
/// per block, and a block wholly at or past the guide's tip reads no segment. The sums would not
/// fit in registers across the guides either way (eight lanes: 11 sums and the rotation's
/// values of one guide exceed 16 registers).
///
/// kSigns: every guide of the curve has a rotation sign (Guides::rotation_sign), so the sign
/// alignment is the product of the guide's sign and the first's, folded into the guide's weight
/// (a negated product is the same float as the product with a negated factor): no reference row,
/// no dot product per point.
template <typename F, bool kMotion, bool kSigns>
void blend_displace_by_guide(const hair::blend::Guides& g, const hair::blend::Curve& c,
                             float* work) {
  static_assert(kLerpsRecords<F> && !kMotionRows<F>);
  using M = MaskOf<F>;
  constexpr int L = lanes_of<F>;
  constexpr int kAllLanes = (1 << L) - 1;
  const F zero = splat(0.0f, F{});
  const F one = splat(1.0f, F{});
  const int n = c.n;
  const int stride = hair::blend::padded_points(n);
  const int end = (n + L - 1) / L * L;
  float* const sums = work + kSumX * stride;
  float* const rotation_sums = work + kRotation0 * stride;
  float* const reference = work + kReference0 * stride;
  float* const motion_sums = work + kMotion0 * stride;
  const auto row = [&](float* rows, int k, int j) { return rows + k * stride + j; };
  // A curve without guides has zero sums.
  if (c.k == 0) {
    for (int j = 0; j < 3 * stride; ++j) sums[j] = 0.0f;
    for (int j = 0; j < 4 * stride; ++j) rotation_sums[j] = 0.0f;
    if (kMotion) {
      for (int j = 0; j < kMotionFloats * stride; ++j) motion_sums[j] = 0.0f;
    }
  }
  float* const arc_row = c.stage != nullptr ? c.stage + 3 * stride : work + kArc * stride;
  fill_arc_row<F>(c, end, arc_row);

  alignas(64) float lane_f[L], lane_dx[L], lane_dy[L], lane_dz[L];
  for (int i = 0; i < c.k; ++i) {
    const int gid = c.ids[i];
    const int start = g.offsets[gid];
    const int last = g.offsets[gid + 1] - start - 1;
    const float w = c.weights[i];
    const F weight = splat(w, F{});
    // With kSigns, the rotation's weight with the guide's alignment to the first guide.
    const F rotation_weight =
        kSigns ? splat(g.rotation_sign[gid] * g.rotation_sign[c.ids[0]] * w, F{}) : weight;
    const F inv_length = splat(g.inv_length[gid], F{});
    const float* records = g.segment_records + hair::blend::kSegmentRecordFloats * start;
    const float* motion_records =
        kMotion ? g.motion_records + hair::blend::kMotionRecordFloats * start : nullptr;
    const unsigned char* segments = c.segments + i * stride;
    const float* fractions = c.fractions + i * stride;
    const float* t = g.points + 4 * (start + last);
    const float* tq = g.rotations + 4 * (start + last);
    const bool first = i == 0;
    for (int j = 0; j < end; j += L) {
      const F u = load(arc_row + j, F{}) * inv_length;
      F px = zero, py = zero, pz = zero, qx = zero, qy = zero, qz = zero, qw = zero, qs = one;
      const int tip_lanes = last > 0 ? lane_bits(!less(u, one)) : kAllLanes;
      if (tip_lanes != kAllLanes) {
        F p[3], q[4], ends2;
        lerp_segment_records<true>(records, segments + j, fractions + j, p, q, ends2);
        const F f = load(fractions + j, F{});
        px = p[0];
        py = p[1];
        pz = p[2];
        qx = q[0];
        qy = q[1];
        qz = q[2];
        qw = q[3];
        qs = interpolated_inverse_norm(f, ends2);
        if constexpr (kMotion) store(lane_f, f);
      }
      if (tip_lanes != 0) {
        // At and past the tip: the tip's rotation, the tip or its extension, the tip's motion
        // carried rigidly (as in blend_displace_lanes).
        const M tip = last > 0 ? !less(u, one) : greater_equal(u, u);
        F tx, ty, tz;
        read_at_tip(g, gid, t, tq, u, tip, px, py, pz, qx, qy, qz, qw, qs, tx, ty, tz);
        if constexpr (kMotion) {
          store(lane_dx, px - tx);
          store(lane_dy, py - ty);
          store(lane_dz, pz - tz);
        }
      }
      // The sums: the first guide's products added to zeros (as the registers start), later
      // guides' to the rows, sign-aligned with the first guide's rotation.
      F wq = rotation_weight * qs;
      const F p_values[3] = {px, py, pz};
      const F q_values[4] = {qx, qy, qz, qw};
      if (first) {
        for (int k = 0; k < 3; ++k) store(row(sums, k, j), mul_add(weight, p_values[k], zero));
        for (int k = 0; k < 4; ++k) {
          if constexpr (!kSigns) store(row(reference, k, j), q_values[k]);
          store(row(rotation_sums, k, j), mul_add(wq, q_values[k], zero));
        }
      } else if constexpr (kSigns) {
        for (int k = 0; k < 3; ++k)
          store(row(sums, k, j), mul_add(weight, p_values[k], load(row(sums, k, j), F{})));
        for (int k = 0; k < 4; ++k) {
          store(row(rotation_sums, k, j),
                mul_add(wq, q_values[k], load(row(rotation_sums, k, j), F{})));
        }
      } else {
        for (int k = 0; k < 3; ++k)
          store(row(sums, k, j), mul_add(weight, p_values[k], load(row(sums, k, j), F{})));
        const F dot = mul_add(qw, load(row(reference, 3, j), F{}),
                              mul_add(qz, load(row(reference, 2, j), F{}),
                                      mul_add(qy, load(row(reference, 1, j), F{}),
                                              qx * load(row(reference, 0, j), F{}))));
        wq = select(less(dot, zero), negate(wq), wq);
        for (int k = 0; k < 4; ++k) {
          store(row(rotation_sums, k, j),
                mul_add(wq, q_values[k], load(row(rotation_sums, k, j), F{})));
        }
      }
      if constexpr (kMotion) {
        // Each lane's motion, 12 floats per point: from its motion record, or carried from the tip.
        float* acc = motion_sums + kMotionFloats * j;
        const float* tl = g.tip_linear + 48 * gid;
        const auto lerp = [&](int l) {
          motion_lerp_record(acc + kMotionFloats * l,
                             motion_records + hair::blend::kMotionRecordFloats * segments[j + l],
                             lane_f[l], w, first, F{});
        };
        const auto carry = [&](int l) {
          motion_carry(acc + kMotionFloats * l, tl, lane_dx[l], lane_dy[l], lane_dz[l], w, first,
                       F{});
        };
        if (tip_lanes == 0) {
          for (int l = 0; l < L; ++l) lerp(l);
        } else if (tip_lanes == kAllLanes) {
          for (int l = 0; l < L; ++l) carry(l);
        } else {
          for (int l = 0; l < L; ++l) (tip_lanes >> l & 1) != 0 ? carry(l) : lerp(l);
        }
      }
    }
  }
  // The displacement, block by block.
  for (int j = 0; j < end; j += L) {
    displace_block<true>(c, j, load(row(sums, 0, j), F{}), load(row(sums, 1, j), F{}),
                         load(row(sums, 2, j), F{}), load(row(rotation_sums, 0, j), F{}),
                         load(row(rotation_sums, 1, j), F{}), load(row(rotation_sums, 2, j), F{}),
                         load(row(rotation_sums, 3, j), F{}));
  }
}

/// a x b, component by component (each difference of products rounded twice).
template <typename F>
void cross_lanes(F ax, F ay, F az, F bx, F by, F bz, F& rx, F& ry, F& rz) {
  rx = mul_sub(ay, bz, az * by);
  ry = mul_sub(az, bx, ax * bz);
  rz = mul_sub(ax, by, ay * bx);
}

/// The motion of the points from the sums blend_displace_lanes<F, *, true> left in `work`
/// (the packed motion: v, a, w, alpha, 3 floats each) and the final positions.
template <typename F, bool kSwing, bool kAccel>
void transport_lanes(const float* work, int n, const float* out, float* velocity,
                     float* acceleration) {
  constexpr int L = lanes_of<F>;
  const int stride = hair::blend::padded_points(n);
  const int end = (n + L - 1) / L * L;
  const auto sum = [&](int k, int j) { return load(work + k * stride + j, F{}); };
  const float* motion_sums = work + kMotion0 * stride;
  alignas(64) int index[L];
  for (int j = 0; j < end; j += L) {
    const int count = n - j < L ? n - j : L;
    F vx, vy, vz, ax, ay, az, wx, wy, wz, alpha_x, alpha_y, alpha_z;
    if constexpr (kMotionRows<F>) {
      F* motion[kMotionFloats] = {&vx, &vy, &vz, &ax,      &ay,      &az,
                                  &wx, &wy, &wz, &alpha_x, &alpha_y, &alpha_z};
      for (int k = 0; k < kMotionFloats; ++k) *motion[k] = sum(kMotion0 + k, j);
    } else {
      // The points' motion records into lanes.
      for (int l = 0; l < L; ++l) index[l] = kMotionFloats * (j + l);
      load4(motion_sums, index, vx, vy, vz, ax);
      load4(motion_sums + 4, index, ay, az, wx, wy);
      load4(motion_sums + 8, index, wz, alpha_x, alpha_y, alpha_z);
    }
    if constexpr (!kSwing) {
      store_xyz(velocity, j, count, vx, vy, vz);
      if constexpr (kAccel) store_xyz(acceleration, j, count, ax, ay, az);
      continue;
    }
    // r = out - blend
    F px, py, pz;
    load_xyz(out, j, count, px, py, pz);
    const F rx = px - sum(kSumX, j), ry = py - sum(kSumY, j), rz = pz - sum(kSumZ, j);
    F cx, cy, cz;
    cross_lanes(wx, wy, wz, rx, ry, rz, cx, cy, cz);
    store_xyz(velocity, j, count, vx + cx, vy + cy, vz + cz);
    if constexpr (kAccel) {
      F ex, ey, ez, fx, fy, fz;
      cross_lanes(alpha_x, alpha_y, alpha_z, rx, ry, rz, ex, ey, ez);
      cross_lanes(wx, wy, wz, cx, cy, cz, fx, fy, fz);
      store_xyz(acceleration, j, count, (ax + ex) + fx, (ay + ey) + fy, (az + ez) + fz);
    }
  }
}

template <typename F>
void transport_variant(const float* work, int n, const float* out, bool swing, float* velocity,
                       float* acceleration) {
  if (swing) {
    if (acceleration != nullptr) {
      transport_lanes<F, true, true>(work, n, out, velocity, acceleration);
    } else {
      transport_lanes<F, true, false>(work, n, out, velocity, nullptr);
    }
  } else if (acceleration != nullptr) {
    transport_lanes<F, false, true>(work, n, out, velocity, acceleration);
  } else {
    transport_lanes<F, false, false>(work, n, out, velocity, nullptr);
  }
}

template <typename F, bool kLerp>
void blend_displace_copy(const hair::blend::Guides& g, const hair::blend::Curve& c, float* work,
                         bool rotation, bool motion) {
  if (rotation) {
    if constexpr (kLerp) {
      // Whether every guide of the curve has a rotation sign (Guides::rotation_sign).
      bool signs = g.rotation_sign != nullptr;
      for (int i = 0; i < c.k && signs; ++i) signs = g.rotation_sign[c.ids[i]] != 0.0f;
      if (motion) {
        if (signs) {
          blend_displace_by_guide<F, true, true>(g, c, work);
        } else {
          blend_displace_by_guide<F, true, false>(g, c, work);
        }
      } else if (signs) {
        blend_displace_by_guide<F, false, true>(g, c, work);
      } else {
        blend_displace_by_guide<F, false, false>(g, c, work);
      }
    } else if (motion) {
      blend_displace_lanes<F, true, true, false>(g, c, work);
    } else {
      blend_displace_lanes<F, true, false, false>(g, c, work);
    }
  } else if (motion) {
    blend_displace_lanes<F, false, true, kLerp>(g, c, work);
  } else {
    blend_displace_lanes<F, false, false, kLerp>(g, c, work);
  }
}

template <typename F>
void blend_displace_variant(const hair::blend::Guides& g, const hair::blend::Curve& c, float* work,
                            bool rotation, bool motion) {
  if constexpr (kLerpsRecords<F>) {
    if (c.segments != nullptr && c.fractions != nullptr && g.segment_records != nullptr &&
        (!motion || g.motion_records != nullptr)) {
      blend_displace_copy<F, true>(g, c, work, rotation, motion);
      return;
    }
  }
  blend_displace_copy<F, false>(g, c, work, rotation, motion);
}
