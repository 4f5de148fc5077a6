#include "hair/capture.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "parallel.h"
#include "spatial_index.h"

namespace hair {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Criteria of one pass, interpolated from strict to relaxed.
struct PassCriteria {
  double radius_scale;
  double max_angle;
  double min_length_ratio;
  double max_length_ratio;
};

PassCriteria pass_criteria(const Params& p, int pass) {
  const double t = p.iterations > 1 ? double(pass) / (p.iterations - 1) : 0.0;
  const auto lerp = [t](double a, double b) { return a + (b - a) * t; };
  return {lerp(p.radius_scale, p.radius_scale_relaxed), lerp(p.max_angle, p.max_angle_relaxed),
          lerp(p.min_length_ratio, p.min_length_ratio_relaxed),
          lerp(p.max_length_ratio, p.max_length_ratio_relaxed)};
}

/// Unnormalised kernel weight of a candidate at distance d for effective radius r.
double kernel_weight(WeightKernel kernel, double d, double r) {
  switch (kernel) {
    case WeightKernel::Shepard:
      if (!std::isfinite(r)) return 1.0 / (d * d);
      {
        const double x = std::max(0.0, r - d) / (r * d);
        return x * x;
      }
    case WeightKernel::Gaussian: {
      const double q = std::isfinite(r) ? 3.0 * d / r : 0.0;
      return std::max(0.0, std::exp(-0.5 * q * q) - std::exp(-4.5));
    }
    case WeightKernel::Uniform:
      return 1.0;
  }
  return 1.0;
}

/// Local guide spacing h(x): mean of the 2nd..(m+1)-th nearest distinct guide roots.
class Spacing {
 public:
  Spacing(std::vector<Vec3d> distinct_roots, int neighbors)
      : roots_(std::move(distinct_roots)), neighbors_(neighbors) {
    std::vector<int> ids(roots_.size());
    std::iota(ids.begin(), ids.end(), 0);
    index_ = std::make_unique<SpatialIndex>(roots_, ids);
  }
  double at(const Vec3d& x, std::vector<Neighbor>& scratch) const {
    if (roots_.size() < 2) return kInf;
    index_->nearest(x, neighbors_ + 1, scratch);
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 1; i < scratch.size(); ++i, ++n) sum += scratch[i].distance;
    return n > 0 ? sum / n : kInf;
  }

 private:
  std::vector<Vec3d> roots_;
  int neighbors_;
  std::unique_ptr<SpatialIndex> index_;
};

std::string curve_list(const std::vector<int>& ids, std::size_t total) {
  std::ostringstream out;
  for (std::size_t i = 0; i < ids.size(); ++i) out << (i ? ", " : "") << ids[i];
  if (total > ids.size()) out << " and " << total - ids.size() << " more";
  return out.str();
}

/// Fills frame neighbours, degenerate flags and guide_max_u; shared by both capture paths.
void finish_capture(const std::vector<CurveFeature>& curves,
                    const std::vector<CurveFeature>& guides, const SpatialIndex& guide_index,
                    const Params& params, Capture& capture, CaptureStats& stats) {
  const int guides_num = static_cast<int>(guides.size());
  capture.guide_degenerate.resize(guides_num);
  for (int g = 0; g < guides_num; ++g) capture.guide_degenerate[g] = guides[g].degenerate ? 1 : 0;

  std::vector<std::vector<int>> neighbors(guides_num);
  parallel_for(guides_num, 64, [&](int begin, int end) {
    std::vector<Neighbor> found;
    for (int g = begin; g < end; ++g) {
      if (guides[g].degenerate) continue;
      guide_index.nearest(guides[g].root, params.frame_neighbors, found);
      std::vector<int>& list = neighbors[g];
      for (const Neighbor& n : found) list.push_back(n.index);
      if (std::find(list.begin(), list.end(), g) == list.end()) list.back() = g;
    }
  });
  capture.frame_neighbor_offsets.assign(1, 0);
  capture.frame_neighbors.clear();
  for (int g = 0; g < guides_num; ++g) {
    capture.frame_neighbors.insert(capture.frame_neighbors.end(), neighbors[g].begin(),
                                   neighbors[g].end());
    capture.frame_neighbor_offsets.push_back(static_cast<int>(capture.frame_neighbors.size()));
  }

  capture.guide_max_u.assign(guides_num, 1.0f);
  std::vector<int> far_reads;
  std::size_t far_total = 0;
  stats.guides_per_curve.assign(params.max_guides + 1, 0);
  for (int c = 0; c < capture.curves_num(); ++c) {
    const auto ids = capture.guides_of(c);
    if (ids.empty()) continue;
    if (static_cast<int>(ids.size()) >= static_cast<int>(stats.guides_per_curve.size())) {
      stats.guides_per_curve.resize(ids.size() + 1, 0);
    }
    ++stats.guides_per_curve[ids.size()];
    bool far = false;
    for (const int g : ids) {
      const double u = curves[c].length / guides[g].length;
      capture.guide_max_u[g] = std::max(capture.guide_max_u[g], static_cast<float>(u));
      far = far || u > 4.0;
    }
    if (far) {
      ++far_total;
      if (far_reads.size() < 10) far_reads.push_back(c);
    }
  }
  if (far_total > 0) {
    stats.warnings.push_back("curves read a guide past 4 times its length (u > 4): " +
                             curve_list(far_reads, far_total));
  }
}

}  // namespace

std::vector<CurveFeature> compute_curve_features(const CurveSet& curves) {
  std::vector<CurveFeature> features(curves.curves_num());
  const auto positions = curves.positions();
  parallel_for(curves.curves_num(), 1024, [&](int begin, int end) {
    for (int c = begin; c < end; ++c) {
      CurveFeature& f = features[c];
      const IndexRange pts = curves.points(c);
      if (pts.size < 2) continue;
      bool finite = true;
      double length = 0.0;
      for (const int p : pts) {
        finite = finite && positions[p].allFinite();
        if (p > pts.first()) length += (positions[p] - positions[p - 1]).cast<double>().norm();
      }
      if (!finite) continue;
      f.root = positions[pts.first()].cast<double>();
      f.tip = positions[pts.last()].cast<double>();
      f.length = length;
      const double span = (f.tip - f.root).norm();
      if (length <= 0.0 || span <= 1e-9 * length) continue;
      f.direction = (f.tip - f.root) / span;
      f.degenerate = false;
    }
  });
  return features;
}

Capture capture_guides(const CurveSet& groom, const CurveSet& guides_rest, const Params& params,
                       CaptureStats* r_stats) {
  CaptureStats local_stats;
  CaptureStats& stats = r_stats != nullptr ? *r_stats : local_stats;
  stats = CaptureStats();
  const std::vector<CurveFeature> curves = compute_curve_features(groom);
  const std::vector<CurveFeature> guides = compute_curve_features(guides_rest);
  const int curves_num = groom.curves_num();
  const int guides_num = guides_rest.curves_num();
  stats.curves = curves_num;

  std::vector<Vec3d> roots;
  std::vector<int> root_ids;
  std::vector<int> degenerate_guides;
  for (int g = 0; g < guides_num; ++g) {
    if (guides[g].degenerate) {
      degenerate_guides.push_back(g);
      continue;
    }
    roots.push_back(guides[g].root);
    root_ids.push_back(g);
  }
  if (!degenerate_guides.empty()) {
    std::vector<int> shown(
        degenerate_guides.begin(),
        degenerate_guides.begin() + std::min<std::size_t>(10, degenerate_guides.size()));
    stats.warnings.push_back("degenerate guides take no part in capture: " +
                             curve_list(shown, degenerate_guides.size()));
  }
  const SpatialIndex guide_index(roots, root_ids);

  Capture capture;
  capture.iteration.assign(curves_num, -1);
  capture.uncaptured.assign(curves_num, Uncaptured::NoCandidate);
  for (int c = 0; c < curves_num; ++c) {
    if (curves[c].degenerate) capture.uncaptured[c] = Uncaptured::Degenerate;
  }

  const Attribute* existing_guides = groom.curve_attributes().find("guides");
  const Attribute* existing_weights = groom.curve_attributes().find("weights");
  if (existing_guides != nullptr && existing_weights != nullptr) {
    if (!existing_guides->is_array() || !existing_weights->is_array() ||
        !(existing_guides->type() == AttrType::Int32 ||
          existing_guides->type() == AttrType::Int64) ||
        !(existing_weights->type() == AttrType::Float32 ||
          existing_weights->type() == AttrType::Float64)) {
      throw InputError(
          "prim attributes 'guides' and 'weights' must be an int array and a float array");
    }
    stats.from_attributes = true;
    const auto goff = existing_guides->array_offsets();
    const auto woff = existing_weights->array_offsets();
    const auto guide_at = [&](std::int64_t i) -> std::int64_t {
      return existing_guides->type() == AttrType::Int32
                 ? existing_guides->values<std::int32_t>()[i]
                 : existing_guides->values<std::int64_t>()[i];
    };
    const auto weight_at = [&](std::int64_t i) -> double {
      return existing_weights->type() == AttrType::Float32 ? existing_weights->values<float>()[i]
                                                           : existing_weights->values<double>()[i];
    };
    std::vector<int> renormalised;
    std::size_t renormalised_total = 0;
    for (int c = 0; c < curves_num; ++c) {
      const std::string where = "curve " + std::to_string(c) + ": ";
      if (goff[c + 1] - goff[c] != woff[c + 1] - woff[c]) {
        throw InputError(where + "'guides' and 'weights' have different lengths");
      }
      std::vector<std::pair<int, double>> entries;
      double sum = 0.0;
      for (std::int64_t i = goff[c]; i < goff[c + 1]; ++i) {
        const std::int64_t g = guide_at(i);
        const double w = weight_at(woff[c] + (i - goff[c]));
        if (g < 0 || g >= guides_num) {
          throw InputError(where + "'guides' names guide " + std::to_string(g) +
                           ", but there are " + std::to_string(guides_num) + " guides");
        }
        if (guides[g].degenerate)
          throw InputError(where + "'guides' names degenerate guide " + std::to_string(g));
        if (!(w >= 0.0) || !std::isfinite(w)) {
          throw InputError(where + "weight " + std::to_string(w) + " is negative or not finite");
        }
        const auto it = std::find_if(entries.begin(), entries.end(),
                                     [g](const auto& e) { return e.first == g; });
        if (it != entries.end()) {
          it->second += w;
        } else {
          entries.emplace_back(static_cast<int>(g), w);
        }
        sum += w;
      }
      if (entries.empty() || curves[c].degenerate) {
        capture.offsets.push_back(static_cast<int>(capture.guide_ids.size()));
        continue;
      }
      if (sum <= 1e-12) throw InputError(where + "weights sum to " + std::to_string(sum));
      if (std::abs(sum - 1.0) > 1e-3) {
        ++renormalised_total;
        if (renormalised.size() < 10) renormalised.push_back(c);
      }
      std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
        return a.second > b.second || (a.second == b.second && a.first < b.first);
      });
      // Sums within float rounding of 1 are kept as they are, so a capture read back from its
      // own attributes is bit-identical.
      const double scale = std::abs(sum - 1.0) <= 1e-6 ? 1.0 : 1.0 / sum;
      for (const auto& [g, w] : entries) {
        capture.guide_ids.push_back(g);
        capture.weights.push_back(static_cast<float>(w * scale));
      }
      capture.offsets.push_back(static_cast<int>(capture.guide_ids.size()));
      capture.iteration[c] = 0;
      capture.uncaptured[c] = Uncaptured::No;
    }
    if (renormalised_total > 0) {
      stats.warnings.push_back("existing weights do not sum to 1 and were renormalised on curves " +
                               curve_list(renormalised, renormalised_total));
    }
    // The passes that made the capture, when the groom keeps them (a capture written by
    // `hairdeform capture` does), so that deforming from it writes what capturing did.
    const Attribute* passes = groom.curve_attributes().find("capture_iteration");
    const bool keep_passes = passes != nullptr && !passes->is_array() &&
                             passes->type() == AttrType::Int32 && passes->tuple_size() == 1;
    int last_pass = 0;
    for (int c = 0; c < curves_num; ++c) {
      if (capture.iteration[c] < 0) continue;
      if (keep_passes) capture.iteration[c] = std::max(0, passes->values<std::int32_t>()[c]);
      last_pass = std::max(last_pass, capture.iteration[c]);
    }
    stats.per_iteration.assign(last_pass + 1, 0);
    for (int c = 0; c < curves_num; ++c) {
      if (capture.iteration[c] >= 0) ++stats.per_iteration[capture.iteration[c]];
    }
  } else {
    if (existing_guides != nullptr || existing_weights != nullptr) {
      stats.warnings.push_back("the groom has only one of 'guides' and 'weights'; capturing anew");
    }
    // Distinct roots for the spacing estimate.
    std::vector<Vec3d> distinct = roots;
    std::sort(distinct.begin(), distinct.end(), [](const Vec3d& a, const Vec3d& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    const Spacing spacing(std::move(distinct), params.spacing_neighbors);

    // Per curve result slots, filled pass by pass; a curve keeps its first capture.
    const int k_max = params.max_guides;
    std::vector<int> slot_count(curves_num, 0);
    std::vector<int> slot_ids(static_cast<std::size_t>(curves_num) * k_max);
    std::vector<float> slot_weights(static_cast<std::size_t>(curves_num) * k_max);
    stats.per_iteration.assign(params.iterations, 0);
    for (int pass = 0; pass < params.iterations; ++pass) {
      const PassCriteria crit = pass_criteria(params, pass);
      const double cos_max_angle = std::cos(crit.max_angle);
      parallel_for(curves_num, 256, [&](int begin, int end) {
        std::vector<Neighbor> found;
        std::vector<Neighbor> scratch;
        std::vector<Neighbor> candidates;
        std::vector<double> raw;
        for (int c = begin; c < end; ++c) {
          if (capture.iteration[c] >= 0 || curves[c].degenerate) continue;
          const CurveFeature& cf = curves[c];
          const double base = params.radius_mode == RadiusMode::Explicit
                                  ? params.radius
                                  : spacing.at(cf.root, scratch);
          const double radius = crit.radius_scale * base;
          guide_index.radius_search(cf.root, radius, found);
          candidates.clear();
          for (const Neighbor& n : found) {
            const CurveFeature& gf = guides[n.index];
            const double cosine = std::clamp(cf.direction.dot(gf.direction), -1.0, 1.0);
            // Compare angles, not cosines, so that max_angle = pi admits everything.
            if (cosine < cos_max_angle && std::acos(cosine) > crit.max_angle) continue;
            if (gf.length < crit.min_length_ratio * cf.length) continue;
            if (params.use_max_length_ratio && gf.length > crit.max_length_ratio * cf.length)
              continue;
            candidates.push_back(n);
          }
          if (candidates.empty()) continue;
          const int k = std::min<int>(k_max, static_cast<int>(candidates.size()));
          const double effective = static_cast<int>(candidates.size()) > k
                                       ? std::min(radius, candidates[k].distance)
                                       : radius;
          raw.assign(k, 0.0);
          double sum = 0.0;
          if (candidates[0].distance == 0.0 && params.weight_kernel == WeightKernel::Shepard) {
            raw[0] = 1.0;  // a curve rooted on a guide follows that guide alone
            sum = 1.0;
          } else {
            for (int i = 0; i < k; ++i) {
              raw[i] = kernel_weight(params.weight_kernel, candidates[i].distance, effective);
              sum += raw[i];
            }
          }
          if (!(sum > 0.0) || !std::isfinite(sum)) {
            std::fill(raw.begin(), raw.end(), 0.0);
            raw[0] = 1.0;
            sum = 1.0;
          }
          // Highest weight first, ties by guide index; zero weights are dropped.
          std::vector<int> order(k);
          std::iota(order.begin(), order.end(), 0);
          std::sort(order.begin(), order.end(), [&](int a, int b) {
            return raw[a] > raw[b] ||
                   (raw[a] == raw[b] && candidates[a].index < candidates[b].index);
          });
          int count = 0;
          for (const int i : order) {
            if (raw[i] <= 0.0) continue;
            slot_ids[static_cast<std::size_t>(c) * k_max + count] = candidates[i].index;
            slot_weights[static_cast<std::size_t>(c) * k_max + count] =
                static_cast<float>(raw[i] / sum);
            ++count;
          }
          slot_count[c] = count;
          capture.iteration[c] = pass;
        }
      });
      for (int c = 0; c < curves_num; ++c) {
        if (capture.iteration[c] == pass) ++stats.per_iteration[pass];
      }
    }
    for (int c = 0; c < curves_num; ++c) {
      for (int i = 0; i < slot_count[c]; ++i) {
        capture.guide_ids.push_back(slot_ids[static_cast<std::size_t>(c) * k_max + i]);
        capture.weights.push_back(slot_weights[static_cast<std::size_t>(c) * k_max + i]);
      }
      capture.offsets.push_back(static_cast<int>(capture.guide_ids.size()));
      if (slot_count[c] > 0) capture.uncaptured[c] = Uncaptured::No;
    }
  }

  for (int c = 0; c < curves_num; ++c) {
    switch (capture.uncaptured[c]) {
      case Uncaptured::No:
        ++stats.captured;
        break;
      case Uncaptured::Degenerate:
        ++stats.degenerate;
        break;
      case Uncaptured::NoCandidate:
        ++stats.no_candidate;
        break;
    }
  }
  finish_capture(curves, guides, guide_index, params, capture, stats);
  return capture;
}

void write_capture_attributes(const Capture& capture, CurveSet& r_groom) {
  AttributeSet& prims = r_groom.curve_attributes();
  HAIR_CHECK_EQ(capture.curves_num(), r_groom.curves_num());
  prims.remove("guides");
  prims.remove("weights");
  prims.remove("capture_iteration");
  std::vector<std::int64_t> offsets(capture.offsets.begin(), capture.offsets.end());
  prims.add("guides", AttrType::Int32, 1, true)
      .set_arrays<std::int32_t>(
          offsets, std::vector<std::int32_t>(capture.guide_ids.begin(), capture.guide_ids.end()));
  prims.add("weights", AttrType::Float32, 1, true).set_arrays<float>(offsets, capture.weights);
  Attribute& iteration = prims.add("capture_iteration", AttrType::Int32, 1);
  iteration.set_values<std::int32_t>(
      std::vector<std::int32_t>(capture.iteration.begin(), capture.iteration.end()));
}

}  // namespace hair
