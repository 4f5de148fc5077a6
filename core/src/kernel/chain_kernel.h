/// \file
/// Follow-the-leader length preservation (SPEC §5.2) for a batch of curves side by side: one
/// curve after another with one float per lane, sixteen curves in two eight-lane registers with
/// AVX2 (also the AVX-512 copy's). Per point the same operations in every copy, so the same bits;
/// a point whose direction has zero length is placed by the batch's fallback.
///
/// Only for inclusion by the kernel's compiled copies (copy_*.cc), inside an anonymous
/// namespace: no name here may reach the linker, since the copies are compiled for different
/// instruction sets.
#pragma once

#include "lanes.h"

/// max as maxps computes it (the second operand when unordered), for the chain's statistics.
inline float max_of(float a, float b) { return a > b ? a : b; }

/// Follow-the-leader (ChainFn) with one float per lane: the curves one after another, each
/// point with the same operations as the eight-lane version below.
inline float chain_curves(const hair::blend::ChainBatch& b, F1) {
  float worst = 0.0f;
  for (int lane = 0; lane < b.count; ++lane) {
    const hair::blend::ChainLane& c = b.lanes[lane];
    const int n = c.n;
    if (n == 0) continue;
    const int stride = hair::blend::padded_points(n);
    const float* x = c.stage;
    const float* y = x + stride;
    const float* z = y + stride;
    const float* arc = z + stride;
    float px = x[0], py = y[0], pz = z[0];
    c.out[0] = px;
    c.out[1] = py;
    c.out[2] = pz;
    for (int j = 1; j < n; ++j) {
      const float dx = x[j] - px, dy = y[j] - py, dz = z[j] - pz;
      const float len = __builtin_sqrtf(__builtin_fmaf(dz, dz, __builtin_fmaf(dy, dy, dx * dx)));
      const float l = arc[j] - arc[j - 1];
      const float scale = l / len;
      const float ox = px, oy = py, oz = pz;
      px = __builtin_fmaf(dx, scale, px);
      py = __builtin_fmaf(dy, scale, py);
      pz = __builtin_fmaf(dz, scale, pz);
      if (!(len > 0.0f)) {
        float point[3] = {ox, oy, oz};
        b.fallback(b.context, lane, j, point);
        px = point[0];
        py = point[1];
        pz = point[2];
      }
      c.out[3 * j] = px;
      c.out[3 * j + 1] = py;
      c.out[3 * j + 2] = pz;
      if (b.stats) {
        const float sx = px - ox, sy = py - oy, sz = pz - oz;
        const float diff =
            __builtin_sqrtf(__builtin_fmaf(sz, sz, __builtin_fmaf(sy, sy, sx * sx))) - l;
        const float magnitude = max_of(diff, 0.0f - diff);
        worst = max_of(worst, l > 0.0f ? magnitude / l : 0.0f);
      }
    }
  }
  return worst;
}

#if defined(__AVX2__)
/// Follow-the-leader with the curves in the lanes, eight per register and two registers (lanes
/// 0-7, 8-15) stepped side by side, whose chains of dependent square roots and divisions then
/// overlap: per block of eight points the staged rows are transposed so that a step reads one
/// register per coordinate, and the placed points are transposed back and written eight at a time.
inline float chain_curves(const hair::blend::ChainBatch& b, F8) {
  constexpr int kGroups = hair::blend::kChainLanes / 8;
  static_assert(kGroups * 8 == hair::blend::kChainLanes);
  alignas(32) int ns[hair::blend::kChainLanes];
  int longest = 0;
  for (int lane = 0; lane < hair::blend::kChainLanes; ++lane) {
    ns[lane] = lane < b.count ? b.lanes[lane].n : 0;
    longest = ns[lane] > longest ? ns[lane] : longest;
  }
  const int groups = (b.count + 7) / 8;
  const __m256 zero = _mm256_setzero_ps();
  const __m256 one = _mm256_set1_ps(1.0f);
  __m256i n_lanes[kGroups];
  __m256 px[kGroups], py[kGroups], pz[kGroups], previous_arc[kGroups], worst = zero;
  for (int grp = 0; grp < kGroups; ++grp) {
    n_lanes[grp] = _mm256_load_si256(reinterpret_cast<const __m256i*>(ns + 8 * grp));
    px[grp] = py[grp] = pz[grp] = previous_arc[grp] = zero;
  }
  for (int jb = 0; jb < longest; jb += 8) {
    __m256 xs[kGroups][8], ys[kGroups][8], zs[kGroups][8], arcs[kGroups][8];
    for (int grp = 0; grp < groups; ++grp) {
      for (int l = 0; l < 8; ++l) {
        const int lane = 8 * grp + l;
        if (ns[lane] > jb) {
          const int stride = hair::blend::padded_points(ns[lane]);
          const float* row = b.lanes[lane].stage + jb;
          xs[grp][l] = _mm256_loadu_ps(row);
          ys[grp][l] = _mm256_loadu_ps(row + stride);
          zs[grp][l] = _mm256_loadu_ps(row + 2 * stride);
          arcs[grp][l] = _mm256_loadu_ps(row + 3 * stride);
        } else {
          xs[grp][l] = ys[grp][l] = zs[grp][l] = arcs[grp][l] = zero;
        }
      }
      transpose8(xs[grp]);
      transpose8(ys[grp]);
      transpose8(zs[grp]);
      transpose8(arcs[grp]);
    }
    __m256 rx[kGroups][8], ry[kGroups][8], rz[kGroups][8];
    const int steps = longest - jb < 8 ? longest - jb : 8;
    for (int s = 0; s < 8; ++s) {
      for (int grp = 0; grp < groups; ++grp) {
        if (s >= steps) {
          rx[grp][s] = ry[grp][s] = rz[grp][s] = zero;
          continue;
        }
        const int j = jb + s;
        const __m256 active =
            _mm256_castsi256_ps(_mm256_cmpgt_epi32(n_lanes[grp], _mm256_set1_epi32(j)));
        __m256& x = px[grp];
        __m256& y = py[grp];
        __m256& z = pz[grp];
        if (j == 0) {
          x = _mm256_and_ps(active, xs[grp][0]);
          y = _mm256_and_ps(active, ys[grp][0]);
          z = _mm256_and_ps(active, zs[grp][0]);
          previous_arc[grp] = arcs[grp][0];
        } else {
          // A finished lane takes a harmless unit step of length 0.
          const __m256 bx = _mm256_blendv_ps(_mm256_add_ps(x, one), xs[grp][s], active);
          const __m256 by = _mm256_blendv_ps(y, ys[grp][s], active);
          const __m256 bz = _mm256_blendv_ps(z, zs[grp][s], active);
          const __m256 l = _mm256_and_ps(active, _mm256_sub_ps(arcs[grp][s], previous_arc[grp]));
          previous_arc[grp] = arcs[grp][s];
          const __m256 dx = _mm256_sub_ps(bx, x), dy = _mm256_sub_ps(by, y),
                       dz = _mm256_sub_ps(bz, z);
          const __m256 len = _mm256_sqrt_ps(
              _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx))));
          const __m256 scale = _mm256_div_ps(l, len);
          const __m256 ox = x, oy = y, oz = z;
          x = _mm256_fmadd_ps(dx, scale, x);
          y = _mm256_fmadd_ps(dy, scale, y);
          z = _mm256_fmadd_ps(dz, scale, z);
          const int degenerate =
              _mm256_movemask_ps(_mm256_andnot_ps(_mm256_cmp_ps(len, zero, _CMP_GT_OQ), active));
          if (degenerate != 0) {
            alignas(32) float qx[8], qy[8], qz[8], old_x[8], old_y[8], old_z[8];
            _mm256_store_ps(qx, x);
            _mm256_store_ps(qy, y);
            _mm256_store_ps(qz, z);
            _mm256_store_ps(old_x, ox);
            _mm256_store_ps(old_y, oy);
            _mm256_store_ps(old_z, oz);
            for (int l8 = 0; l8 < 8; ++l8) {
              if ((degenerate >> l8 & 1) == 0) continue;
              float point[3] = {old_x[l8], old_y[l8], old_z[l8]};
              b.fallback(b.context, 8 * grp + l8, j, point);
              qx[l8] = point[0];
              qy[l8] = point[1];
              qz[l8] = point[2];
            }
            x = _mm256_load_ps(qx);
            y = _mm256_load_ps(qy);
            z = _mm256_load_ps(qz);
          }
          if (b.stats) {
            const __m256 sx = _mm256_sub_ps(x, ox), sy = _mm256_sub_ps(y, oy),
                         sz = _mm256_sub_ps(z, oz);
            const __m256 placed = _mm256_sqrt_ps(
                _mm256_fmadd_ps(sz, sz, _mm256_fmadd_ps(sy, sy, _mm256_mul_ps(sx, sx))));
            const __m256 diff = _mm256_sub_ps(placed, l);
            const __m256 magnitude = _mm256_max_ps(diff, _mm256_sub_ps(zero, diff));
            const __m256 error =
                _mm256_and_ps(_mm256_cmp_ps(l, zero, _CMP_GT_OQ), _mm256_div_ps(magnitude, l));
            worst = _mm256_max_ps(worst, error);
          }
        }
        rx[grp][s] = x;
        ry[grp][s] = y;
        rz[grp][s] = z;
      }
    }
    for (int grp = 0; grp < groups; ++grp) {
      transpose8(rx[grp]);
      transpose8(ry[grp]);
      transpose8(rz[grp]);
      for (int l = 0; l < 8; ++l) {
        const int lane = 8 * grp + l;
        if (lane >= b.count) break;
        const int count = ns[lane] - jb < 8 ? ns[lane] - jb : 8;
        if (count <= 0) continue;
        float* out = b.lanes[lane].out + 3 * jb;
        if (count == 8) {
          store_xyz8(out, rx[grp][l], ry[grp][l], rz[grp][l]);
        } else {
          store_xyz(out, 0, count, F8{rx[grp][l]}, F8{ry[grp][l]}, F8{rz[grp][l]});
        }
      }
    }
  }
  alignas(32) float w[8];
  _mm256_store_ps(w, worst);
  float r = 0.0f;
  for (const float e : w) r = max_of(r, e);
  return r;
}
#endif

template <typename F>
float chain_variant(const hair::blend::ChainBatch& b) {
  return chain_curves(b, F{});
}
