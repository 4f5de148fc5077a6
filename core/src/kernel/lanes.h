/// \file
/// The lane types of the SIMD kernels: F (floats), I (ints), M (masks) with one lane (F1, any
/// CPU), eight (F8, AVX2) or sixteen (F16, AVX-512F), and the loads, stores, gathers and
/// interleavings the kernels read and write points with. Every operation rounds as the one-lane
/// version does (fused multiply-adds only where written: mul_add, mul_sub), so that a kernel
/// written over a lane type gives the same bits in every copy.
///
/// Only for inclusion by the kernel's compiled copies (copy_*.cc), inside an anonymous
/// namespace: no name here may reach the linker, since the copies are compiled for different
/// instruction sets.
#pragma once

struct F1 {
  float v;
};
struct I1 {
  int v;
};
struct M1 {
  bool v;
};

inline F1 splat(float x, F1) { return {x}; }
inline F1 load(const float* p, F1) { return {*p}; }
inline void store(float* p, F1 x) { *p = x.v; }
inline F1 operator+(F1 a, F1 b) { return {a.v + b.v}; }
inline F1 operator-(F1 a, F1 b) { return {a.v - b.v}; }
inline F1 operator*(F1 a, F1 b) { return {a.v * b.v}; }
inline F1 operator/(F1 a, F1 b) { return {a.v / b.v}; }
/// a b + c and a b - c, rounded once.
inline F1 mul_add(F1 a, F1 b, F1 c) { return {__builtin_fmaf(a.v, b.v, c.v)}; }
inline F1 mul_sub(F1 a, F1 b, F1 c) { return {__builtin_fmaf(a.v, b.v, -c.v)}; }
inline F1 sqrt_lanes(F1 a) { return {__builtin_sqrtf(a.v)}; }
/// min / max with the semantics of minps / maxps (the second operand when unordered).
inline F1 min_lanes(F1 a, F1 b) { return {a.v < b.v ? a.v : b.v}; }
inline F1 max_lanes(F1 a, F1 b) { return {a.v > b.v ? a.v : b.v}; }
inline F1 negate(F1 a) { return {-a.v}; }
inline M1 less(F1 a, F1 b) { return {a.v < b.v}; }
inline M1 greater_equal(F1 a, F1 b) { return {a.v >= b.v}; }
inline M1 operator&(M1 a, M1 b) { return {a.v && b.v}; }
inline M1 operator|(M1 a, M1 b) { return {a.v || b.v}; }
inline M1 operator!(M1 a) { return {!a.v}; }
inline F1 select(M1 m, F1 a, F1 b) { return {m.v ? a.v : b.v}; }
inline int lane_bits(M1 m) { return m.v ? 1 : 0; }
inline I1 splat_int(int x, F1) { return {x}; }
inline I1 operator+(I1 a, I1 b) { return {a.v + b.v}; }
inline I1 step_where(I1 a, M1 m) { return {a.v + (m.v ? 1 : 0)}; }
inline M1 less_int(I1 a, I1 b) { return {a.v < b.v}; }
inline I1 truncate(F1 a) { return {static_cast<int>(a.v)}; }
inline F1 to_float(I1 a) { return {static_cast<float>(a.v)}; }
inline F1 gather(const float* base, I1 i) { return {base[i.v]}; }
/// base[index[lane] / 4] per lane: a value beside a lane's 16-byte record (index in floats).
inline F1 pick_beside_records(const float* base, const int* index, F1) {
  return {base[index[0] >> 2]};
}
inline I1 gather_int(const int* base, I1 i) { return {base[i.v]}; }
inline void store_int(int* p, I1 i) { *p = i.v; }
inline I1 load_bytes(const unsigned char* p, F1) { return {*p}; }
/// Reads four consecutive floats at base + index[lane] for every lane, one vector per float.
inline void load4(const float* base, const int* index, F1& r0, F1& r1, F1& r2, F1& r3) {
  const float* p = base + index[0];
  r0 = {p[0]};
  r1 = {p[1]};
  r2 = {p[2]};
  r3 = {p[3]};
}
/// Reads x, y, z of consecutive 3-float elements (lane l reads element first + min(l, count - 1)).
inline void load_xyz(const float* p, int first, int /*count*/, F1& x, F1& y, F1& z) {
  x = {p[3 * first]};
  y = {p[3 * first + 1]};
  z = {p[3 * first + 2]};
}
template <typename F>
constexpr int lanes_of = 1;

#if defined(__AVX2__)
struct F8 {
  __m256 v;
};
struct I8 {
  __m256i v;
};
struct M8 {
  __m256 v;
};
template <>
constexpr int lanes_of<F8> = 8;

inline F8 splat(float x, F8) { return {_mm256_set1_ps(x)}; }
inline F8 load(const float* p, F8) { return {_mm256_loadu_ps(p)}; }
inline void store(float* p, F8 x) { _mm256_storeu_ps(p, x.v); }
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
inline F8 mul_add(F8 a, F8 b, F8 c) { return {_mm256_fmadd_ps(a.v, b.v, c.v)}; }
inline F8 mul_sub(F8 a, F8 b, F8 c) { return {_mm256_fmsub_ps(a.v, b.v, c.v)}; }
inline F8 sqrt_lanes(F8 a) { return {_mm256_sqrt_ps(a.v)}; }
inline F8 min_lanes(F8 a, F8 b) { return {_mm256_min_ps(a.v, b.v)}; }
inline F8 max_lanes(F8 a, F8 b) { return {_mm256_max_ps(a.v, b.v)}; }
inline F8 negate(F8 a) { return {_mm256_xor_ps(a.v, _mm256_set1_ps(-0.0f))}; }
inline M8 less(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
inline M8 greater_equal(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
inline M8 operator&(M8 a, M8 b) { return {_mm256_and_ps(a.v, b.v)}; }
inline M8 operator|(M8 a, M8 b) { return {_mm256_or_ps(a.v, b.v)}; }
inline M8 operator!(M8 a) {
  return {_mm256_xor_ps(a.v, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))};
}
inline F8 select(M8 m, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, m.v)}; }
inline int lane_bits(M8 m) { return _mm256_movemask_ps(m.v); }
inline I8 splat_int(int x, F8) { return {_mm256_set1_epi32(x)}; }
inline I8 operator+(I8 a, I8 b) { return {_mm256_add_epi32(a.v, b.v)}; }
inline I8 step_where(I8 a, M8 m) { return {_mm256_sub_epi32(a.v, _mm256_castps_si256(m.v))}; }
inline M8 less_int(I8 a, I8 b) { return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(b.v, a.v))}; }
inline I8 truncate(F8 a) { return {_mm256_cvttps_epi32(a.v)}; }
inline F8 to_float(I8 a) { return {_mm256_cvtepi32_ps(a.v)}; }
inline F8 gather(const float* base, I8 i) { return {_mm256_i32gather_ps(base, i.v, 4)}; }
inline F8 pick_beside_records(const float* base, const int* index, F8) {
  // Scalar loads: the eight-lane gather is slow on some AVX2 cores (AMD Zen).
  return {_mm256_setr_ps(base[index[0] >> 2], base[index[1] >> 2], base[index[2] >> 2],
                         base[index[3] >> 2], base[index[4] >> 2], base[index[5] >> 2],
                         base[index[6] >> 2], base[index[7] >> 2])};
}
inline I8 gather_int(const int* base, I8 i) { return {_mm256_i32gather_epi32(base, i.v, 4)}; }
inline void store_int(int* p, I8 i) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), i.v); }
inline I8 load_bytes(const unsigned char* p, F8) {
  return {_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)))};
}
inline void load4(const float* base, const int* index, F8& r0, F8& r1, F8& r2, F8& r3) {
  // Lanes l and l + 4 share a register, then a 4 x 4 transpose within each half.
  const __m256 t0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(base + index[0])),
                                         _mm_loadu_ps(base + index[4]), 1);
  const __m256 t1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(base + index[1])),
                                         _mm_loadu_ps(base + index[5]), 1);
  const __m256 t2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(base + index[2])),
                                         _mm_loadu_ps(base + index[6]), 1);
  const __m256 t3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(base + index[3])),
                                         _mm_loadu_ps(base + index[7]), 1);
  const __m256 lo01 = _mm256_unpacklo_ps(t0, t1);
  const __m256 hi01 = _mm256_unpackhi_ps(t0, t1);
  const __m256 lo23 = _mm256_unpacklo_ps(t2, t3);
  const __m256 hi23 = _mm256_unpackhi_ps(t2, t3);
  r0 = {_mm256_shuffle_ps(lo01, lo23, _MM_SHUFFLE(1, 0, 1, 0))};
  r1 = {_mm256_shuffle_ps(lo01, lo23, _MM_SHUFFLE(3, 2, 3, 2))};
  r2 = {_mm256_shuffle_ps(hi01, hi23, _MM_SHUFFLE(1, 0, 1, 0))};
  r3 = {_mm256_shuffle_ps(hi01, hi23, _MM_SHUFFLE(3, 2, 3, 2))};
}
/// Eight points' x, y, z from 24 interleaved floats: the inverse of interleave_xyz8 (per 128-bit
/// half a 3 x 4 deinterleave; shuffles only, no gathers, which are slow on some AVX2 cores).
inline void deinterleave_xyz8(const float* q, __m256& x, __m256& y, __m256& z) {
  const __m256 r0 = _mm256_loadu_ps(q), r1 = _mm256_loadu_ps(q + 8), r2 = _mm256_loadu_ps(q + 16);
  // Points 0-3 in the low halves, 4-7 in the high ones: m0 = x0 y0 z0 x1, m1 = y1 z1 x2 y2,
  // m2 = z2 x3 y3 z3.
  const __m256 m0 = _mm256_blend_ps(r0, r1, 0xF0);
  const __m256 m1 = _mm256_permute2f128_ps(r0, r2, 0x21);
  const __m256 m2 = _mm256_blend_ps(r1, r2, 0xF0);
  const __m256 xy = _mm256_shuffle_ps(m1, m2, _MM_SHUFFLE(2, 1, 3, 2));  // x2 y2 x3 y3
  const __m256 yz = _mm256_shuffle_ps(m0, m1, _MM_SHUFFLE(1, 0, 2, 1));  // y0 z0 y1 z1
  x = _mm256_shuffle_ps(m0, xy, _MM_SHUFFLE(2, 0, 3, 0));
  y = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));
  z = _mm256_shuffle_ps(yz, m2, _MM_SHUFFLE(3, 0, 3, 1));
}
inline void load_xyz(const float* p, int first, int count, F8& x, F8& y, F8& z) {
  const float* q = p + 3 * first;
  if (count == 8) {
    deinterleave_xyz8(q, x.v, y.v, z.v);
    return;
  }
  // Lanes past the end repeat the last element (their results are not stored).
  alignas(32) float points[24];
  for (int l = 0; l < 8; ++l) {
    const int from = 3 * (l < count ? l : count - 1);
    points[3 * l] = q[from];
    points[3 * l + 1] = q[from + 1];
    points[3 * l + 2] = q[from + 2];
  }
  deinterleave_xyz8(points, x.v, y.v, z.v);
}
/// Transposes eight rows of eight floats in place.
inline void transpose8(__m256* r) {
  const __m256 a0 = _mm256_unpacklo_ps(r[0], r[1]), a1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 a2 = _mm256_unpacklo_ps(r[2], r[3]), a3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 a4 = _mm256_unpacklo_ps(r[4], r[5]), a5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 a6 = _mm256_unpacklo_ps(r[6], r[7]), a7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 b0 = _mm256_shuffle_ps(a0, a2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 b1 = _mm256_shuffle_ps(a0, a2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 b2 = _mm256_shuffle_ps(a1, a3, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 b3 = _mm256_shuffle_ps(a1, a3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 b4 = _mm256_shuffle_ps(a4, a6, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 b5 = _mm256_shuffle_ps(a4, a6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 b6 = _mm256_shuffle_ps(a5, a7, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 b7 = _mm256_shuffle_ps(a5, a7, _MM_SHUFFLE(3, 2, 3, 2));
  r[0] = _mm256_permute2f128_ps(b0, b4, 0x20);
  r[1] = _mm256_permute2f128_ps(b1, b5, 0x20);
  r[2] = _mm256_permute2f128_ps(b2, b6, 0x20);
  r[3] = _mm256_permute2f128_ps(b3, b7, 0x20);
  r[4] = _mm256_permute2f128_ps(b0, b4, 0x31);
  r[5] = _mm256_permute2f128_ps(b1, b5, 0x31);
  r[6] = _mm256_permute2f128_ps(b2, b6, 0x31);
  r[7] = _mm256_permute2f128_ps(b3, b7, 0x31);
}
/// Eight points' x, y, z lanes interleaved: per 128-bit half (points 0-3 in the low halves,
/// 4-7 in the high ones) r0 = x0 y0 z0 x1, r1 = y1 z1 x2 y2, r2 = z2 x3 y3 z3.
inline void interleave_xyz8(__m256 x, __m256 y, __m256 z, __m256& r0, __m256& r1, __m256& r2) {
  const __m256 xy = _mm256_unpacklo_ps(x, y), xy_hi = _mm256_unpackhi_ps(x, y);
  const __m256 yz = _mm256_unpacklo_ps(y, z), yz_hi = _mm256_unpackhi_ps(y, z);
  const __m256 zx = _mm256_unpacklo_ps(z, x), zx_hi = _mm256_unpackhi_ps(z, x);
  r0 = _mm256_shuffle_ps(xy, zx, _MM_SHUFFLE(3, 0, 1, 0));
  r1 = _mm256_shuffle_ps(yz, xy_hi, _MM_SHUFFLE(1, 0, 3, 2));
  r2 = _mm256_shuffle_ps(zx_hi, yz_hi, _MM_SHUFFLE(3, 2, 3, 0));
}
/// Writes eight points' x, y, z lanes as 24 interleaved floats.
inline void store_xyz8(float* p, __m256 x, __m256 y, __m256 z) {
  __m256 r0, r1, r2;
  interleave_xyz8(x, y, z, r0, r1, r2);
  _mm256_storeu_ps(p, _mm256_permute2f128_ps(r0, r1, 0x20));
  _mm256_storeu_ps(p + 8, _mm256_permute2f128_ps(r2, r0, 0x30));
  _mm256_storeu_ps(p + 16, _mm256_permute2f128_ps(r1, r2, 0x31));
}
/// Writes x, y, z lanes to consecutive 3-float elements from `first` (count of them).
inline void store_xyz(float* p, int first, int count, F8 x, F8 y, F8 z) {
  if (count == 8) {
    store_xyz8(p + 3 * first, x.v, y.v, z.v);
    return;
  }
  alignas(32) float xs[8], ys[8], zs[8];
  _mm256_store_ps(xs, x.v);
  _mm256_store_ps(ys, y.v);
  _mm256_store_ps(zs, z.v);
  for (int l = 0; l < count; ++l) {
    p[3 * (first + l)] = xs[l];
    p[3 * (first + l) + 1] = ys[l];
    p[3 * (first + l) + 2] = zs[l];
  }
}
#endif

#if defined(__AVX512F__)
struct F16 {
  __m512 v;
};
struct I16 {
  __m512i v;
};
struct M16 {
  __mmask16 v;
};
template <>
constexpr int lanes_of<F16> = 16;

inline F16 splat(float x, F16) { return {_mm512_set1_ps(x)}; }
inline F16 load(const float* p, F16) { return {_mm512_loadu_ps(p)}; }
inline void store(float* p, F16 x) { _mm512_storeu_ps(p, x.v); }
inline F16 operator+(F16 a, F16 b) { return {_mm512_add_ps(a.v, b.v)}; }
inline F16 operator-(F16 a, F16 b) { return {_mm512_sub_ps(a.v, b.v)}; }
inline F16 operator*(F16 a, F16 b) { return {_mm512_mul_ps(a.v, b.v)}; }
inline F16 operator/(F16 a, F16 b) { return {_mm512_div_ps(a.v, b.v)}; }
inline F16 mul_add(F16 a, F16 b, F16 c) { return {_mm512_fmadd_ps(a.v, b.v, c.v)}; }
inline F16 mul_sub(F16 a, F16 b, F16 c) { return {_mm512_fmsub_ps(a.v, b.v, c.v)}; }
inline F16 sqrt_lanes(F16 a) { return {_mm512_sqrt_ps(a.v)}; }
inline F16 min_lanes(F16 a, F16 b) { return {_mm512_min_ps(a.v, b.v)}; }
inline F16 max_lanes(F16 a, F16 b) { return {_mm512_max_ps(a.v, b.v)}; }
inline F16 negate(F16 a) {
  return {_mm512_castsi512_ps(
      _mm512_xor_epi32(_mm512_castps_si512(a.v), _mm512_set1_epi32(INT32_MIN)))};
}
inline M16 less(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline M16 greater_equal(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ)}; }
inline M16 operator&(M16 a, M16 b) { return {static_cast<__mmask16>(a.v & b.v)}; }
inline M16 operator|(M16 a, M16 b) { return {static_cast<__mmask16>(a.v | b.v)}; }
inline M16 operator!(M16 a) { return {static_cast<__mmask16>(~a.v)}; }
inline F16 select(M16 m, F16 a, F16 b) { return {_mm512_mask_blend_ps(m.v, b.v, a.v)}; }
inline int lane_bits(M16 m) { return m.v; }
inline I16 splat_int(int x, F16) { return {_mm512_set1_epi32(x)}; }
inline I16 operator+(I16 a, I16 b) { return {_mm512_add_epi32(a.v, b.v)}; }
inline I16 step_where(I16 a, M16 m) {
  return {_mm512_mask_add_epi32(a.v, m.v, a.v, _mm512_set1_epi32(1))};
}
inline M16 less_int(I16 a, I16 b) { return {_mm512_cmplt_epi32_mask(a.v, b.v)}; }
inline I16 truncate(F16 a) { return {_mm512_cvttps_epi32(a.v)}; }
inline F16 to_float(I16 a) { return {_mm512_cvtepi32_ps(a.v)}; }
inline F16 gather(const float* base, I16 i) { return {_mm512_i32gather_ps(i.v, base, 4)}; }
inline F16 pick_beside_records(const float* base, const int* index, F16) {
  const __m512i records = _mm512_srli_epi32(_mm512_load_si512(index), 2);
  return {_mm512_i32gather_ps(records, base, 4)};
}
inline I16 gather_int(const int* base, I16 i) { return {_mm512_i32gather_epi32(i.v, base, 4)}; }
inline void store_int(int* p, I16 i) { _mm512_storeu_si512(p, i.v); }
inline I16 load_bytes(const unsigned char* p, F16) {
  return {_mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)))};
}
inline void load4(const float* base, const int* index, F16& r0, F16& r1, F16& r2, F16& r3) {
  // Lanes l, l + 4, l + 8 and l + 12 share a register, then a 4 x 4 transpose per 128 bits.
  __m512 t[4];
  for (int l = 0; l < 4; ++l) {
    __m512 r = _mm512_castps128_ps512(_mm_loadu_ps(base + index[l]));
    r = _mm512_insertf32x4(r, _mm_loadu_ps(base + index[l + 4]), 1);
    r = _mm512_insertf32x4(r, _mm_loadu_ps(base + index[l + 8]), 2);
    t[l] = _mm512_insertf32x4(r, _mm_loadu_ps(base + index[l + 12]), 3);
  }
  const __m512 lo01 = _mm512_unpacklo_ps(t[0], t[1]);
  const __m512 hi01 = _mm512_unpackhi_ps(t[0], t[1]);
  const __m512 lo23 = _mm512_unpacklo_ps(t[2], t[3]);
  const __m512 hi23 = _mm512_unpackhi_ps(t[2], t[3]);
  r0 = {_mm512_shuffle_ps(lo01, lo23, _MM_SHUFFLE(1, 0, 1, 0))};
  r1 = {_mm512_shuffle_ps(lo01, lo23, _MM_SHUFFLE(3, 2, 3, 2))};
  r2 = {_mm512_shuffle_ps(hi01, hi23, _MM_SHUFFLE(1, 0, 1, 0))};
  r3 = {_mm512_shuffle_ps(hi01, hi23, _MM_SHUFFLE(3, 2, 3, 2))};
}
/// The first `floats` bits set (at most 16).
inline __mmask16 first_lanes(int floats) {
  return floats >= 16  ? __mmask16(0xFFFF)
         : floats <= 0 ? __mmask16(0)
                       : static_cast<__mmask16>((1u << floats) - 1u);
}
// Sixteen interleaved points are 48 floats, three registers; the permutations between them.
// Coordinate k of lane l is float 3 l + k: it comes from registers 0 and 1 where that is below
// 32 (kXyzPickLow), then from register 2 into the other lanes (kXyzPickHigh).
alignas(64) constexpr int kXyzPickLow[3][16] = {
    {0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0},
    {1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0},
    {2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0}};
alignas(64) constexpr int kXyzPickHigh[3][16] = {
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29},
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30},
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31}};
/// Lanes past `count` read zeros (their results are not stored).
inline void load_xyz(const float* p, int first, int count, F16& x, F16& y, F16& z) {
  const float* q = p + 3 * first;
  const int floats = 3 * count;
  const __m512 r0 = _mm512_maskz_loadu_ps(first_lanes(floats), q);
  const __m512 r1 = _mm512_maskz_loadu_ps(first_lanes(floats - 16), q + 16);
  const __m512 r2 = _mm512_maskz_loadu_ps(first_lanes(floats - 32), q + 32);
  F16* out[3] = {&x, &y, &z};
  for (int k = 0; k < 3; ++k) {
    const __m512i pick_low = _mm512_load_si512(kXyzPickLow[k]);
    const __m512i pick_high = _mm512_load_si512(kXyzPickHigh[k]);
    out[k]->v = _mm512_permutex2var_ps(_mm512_permutex2var_ps(r0, pick_low, r1), pick_high, r2);
  }
}
// The inverse: float e of register r is coordinate (16 r + e) % 3 of lane (16 r + e) / 3; x
// and y come from one permutation of those two (kXyzPlaceXy), z is put into its floats
// (kXyzZFloats) by a second (kXyzPlaceZ).
alignas(64) constexpr int kXyzPlaceXy[3][16] = {
    {0, 16, 0, 1, 17, 1, 2, 18, 2, 3, 19, 3, 4, 20, 4, 5},
    {21, 5, 6, 22, 6, 7, 23, 7, 8, 24, 8, 9, 25, 9, 10, 26},
    {10, 11, 27, 11, 12, 28, 12, 13, 29, 13, 14, 30, 14, 15, 31, 15}};
alignas(64) constexpr int kXyzPlaceZ[3][16] = {
    {0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5},
    {5, 5, 6, 6, 6, 7, 7, 7, 8, 8, 8, 9, 9, 9, 10, 10},
    {10, 11, 11, 11, 12, 12, 12, 13, 13, 13, 14, 14, 14, 15, 15, 15}};
constexpr __mmask16 kXyzZFloats[3] = {0x4924, 0x2492, 0x9249};
inline void interleave_xyz16(__m512 x, __m512 y, __m512 z, __m512* r) {
  for (int k = 0; k < 3; ++k) {
    const __m512 xy = _mm512_permutex2var_ps(x, _mm512_load_si512(kXyzPlaceXy[k]), y);
    r[k] = _mm512_mask_permutexvar_ps(xy, kXyzZFloats[k], _mm512_load_si512(kXyzPlaceZ[k]), z);
  }
}
inline void store_xyz(float* p, int first, int count, F16 x, F16 y, F16 z) {
  __m512 r[3];
  interleave_xyz16(x.v, y.v, z.v, r);
  float* q = p + 3 * first;
  if (count == 16) {
    _mm512_storeu_ps(q, r[0]);
    _mm512_storeu_ps(q + 16, r[1]);
    _mm512_storeu_ps(q + 32, r[2]);
    return;
  }
  const int floats = 3 * count;
  _mm512_mask_storeu_ps(q, first_lanes(floats), r[0]);
  _mm512_mask_storeu_ps(q + 16, first_lanes(floats - 16), r[1]);
  _mm512_mask_storeu_ps(q + 32, first_lanes(floats - 32), r[2]);
}
#endif

template <typename F>
using IntOf = decltype(splat_int(0, F{}));
template <typename F>
using MaskOf = decltype(less(F{}, F{}));

inline void store_xyz(float* p, int first, int count, F1 x, F1 y, F1 z) {
  if (count == 0) return;
  p[3 * first] = x.v;
  p[3 * first + 1] = y.v;
  p[3 * first + 2] = z.v;
}
