#include "real_scenes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/frames.h"
#include "hair/io/houdini.h"
#include "hair/node.h"
#include "hair/skin.h"
#include "pipeline.h"

namespace hair::app {
namespace {

namespace fs = std::filesystem;

/// A real groom on its skin with the skin's animation.
struct RealScene {
  std::string name;
  std::string description;
  CurveSet fur;
  Mesh skin_rest;
  /// Skin point positions per frame, frames first_frame, first_frame + 1, ...
  std::vector<std::vector<Vec3f>> skin_frames;
  int first_frame = 1;
  double fps = 24.0;
  int guides = 0;
  /// The skin animation as given (a .pc2 file), or empty when the scene writes its own.
  std::string skin_anim_file;
};

CurveSet concatenate(const std::vector<CurveSet>& parts) {
  std::vector<int> counts;
  for (const CurveSet& part : parts) {
    for (int c = 0; c < part.curves_num(); ++c) counts.push_back(part.points(c).size);
  }
  CurveSet out(counts);
  auto positions = out.positions_for_write();
  std::size_t at = 0;
  for (const CurveSet& part : parts) {
    std::copy(part.positions().begin(), part.positions().end(), positions.begin() + at);
    at += part.positions().size();
  }
  return out;
}

RealScene bear_scene(const fs::path& data) {
  RealScene s;
  s.name = "bear";
  s.description = "TressFX bear fur on its walking body (41 frames at 30 fps)";
  const fs::path dir = data / "tressfx_bear";
  s.fur = io::read_curves(dir / "bear.tfx");
  // The body is the OBJ's first 21,481 vertices (the point cache's); the faces on the rest
  // (eyes, claws) are not skin.
  const fs::path obj = dir / "bear_bindpose_from_sdkmesh.obj";
  const Mesh whole = io::read_mesh(obj);
  s.skin_anim_file = (dir / "bear_body_walk_41f.pc2.sc").string();
  const io::PointCache cache = io::read_pc2(s.skin_anim_file);
  const int body = cache.points_num;
  if (whole.points_num() < body) {
    throw io::IoError(obj, "has " + std::to_string(whole.points_num()) +
                               " points, the walk cache " + std::to_string(body));
  }
  std::vector<int> face_offsets{0};
  std::vector<int> corners;
  for (int f = 0; f < whole.faces_num(); ++f) {
    const IndexRange range = whole.face_corners(f);
    const auto face = whole.corner_points().subspan(range.start, range.size);
    if (std::all_of(face.begin(), face.end(), [&](int p) { return p < body; })) {
      corners.insert(corners.end(), face.begin(), face.end());
      face_offsets.push_back(static_cast<int>(corners.size()));
    }
  }
  const auto rest = whole.positions();
  s.skin_rest = Mesh(std::vector<Vec3f>(rest.begin(), rest.begin() + body), face_offsets, corners);
  for (int i = 0; i < cache.samples_num; ++i) {
    const auto sample = cache.sample(i);
    s.skin_frames.emplace_back(sample.begin(), sample.end());
  }
  s.first_frame = static_cast<int>(std::lround(cache.start_frame));
  s.fps = 30.0;
  s.guides = 1200;
  return s;
}

RealScene ponytail_scene(const fs::path& data) {
  RealScene s;
  s.name = "ponytail";
  s.description = "TressFX ponytail on its head, turning and nodding (48 frames at 24 fps)";
  const fs::path dir = data / "tressfx_ponytail";
  std::vector<CurveSet> parts;
  for (const char* file : {"front_top.tfx", "side.tfx", "back.tfx", "tail.tfx"})
    parts.push_back(io::read_curves(dir / file));
  s.fur = concatenate(parts);
  s.skin_rest = io::read_mesh(dir / "ponytail_head_and_bands.obj");
  // Head motion: a turn and a nod about a pivot at the base of the skull, eased in and out.
  const Bounds3f b = compute_bounds(s.skin_rest.positions());
  const Vec3f pivot(0.5f * (b.min.x() + b.max.x()), b.min.y(), 0.5f * (b.min.z() + b.max.z()));
  const int frames = 48;
  for (int f = 0; f < frames; ++f) {
    const double t = double(f) / (frames - 1);
    const double turn = 0.6 * std::sin(2.0 * M_PI * t);                       // yaw, radians
    const double nod = 0.25 * std::sin(4.0 * M_PI * t) * std::sin(M_PI * t);  // pitch
    const Eigen::Matrix3f r = (Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(nod, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix()
                                  .cast<float>();
    const Vec3f shift(0.0f, 2.0f * float(std::sin(2.0 * M_PI * t)), 0.0f);
    std::vector<Vec3f> frame;
    frame.reserve(s.skin_rest.points_num());
    for (const Vec3f& p : s.skin_rest.positions()) frame.push_back(r * (p - pivot) + pivot + shift);
    s.skin_frames.push_back(std::move(frame));
  }
  s.fps = 24.0;
  s.guides = 150;
  return s;
}

/// Farthest-point sampling of the roots: `count` strands spread evenly over the groom.
std::vector<int> spread_curves(const CurveSet& curves, int count) {
  const int n = curves.curves_num();
  count = std::min(count, n);
  std::vector<float> distance(n, std::numeric_limits<float>::infinity());
  std::vector<int> chosen;
  int next = 0;
  for (int k = 0; k < count; ++k) {
    chosen.push_back(next);
    const Vec3f root = curves.positions()[curves.points(next).start];
    int farthest = 0;
    for (int c = 0; c < n; ++c) {
      distance[c] =
          std::min(distance[c], (curves.positions()[curves.points(c).start] - root).squaredNorm());
      if (distance[c] > distance[farthest]) farthest = c;
    }
    next = farthest;
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

/// Skin point velocities and accelerations at frame i by centred differences (one-sided at the
/// ends), in units per second.
void skin_motion(const RealScene& s, std::size_t i, std::vector<Vec3f>& r_v,
                 std::vector<Vec3f>& r_a) {
  const std::size_t last = s.skin_frames.size() - 1;
  const std::size_t lo = i == 0 ? 0 : i - 1;
  const std::size_t hi = std::min(i + 1, last);
  const float h = static_cast<float>(1.0 / s.fps);
  const auto& p0 = s.skin_frames[lo];
  const auto& p1 = s.skin_frames[i];
  const auto& p2 = s.skin_frames[hi];
  r_v.resize(p1.size());
  r_a.resize(p1.size());
  for (std::size_t k = 0; k < p1.size(); ++k) {
    r_v[k] = hi > lo ? Vec3f((p2[k] - p0[k]) / (float(hi - lo) * h)) : Vec3f::Zero();
    r_a[k] = hi - lo == 2 ? Vec3f((p2[k] - 2.0f * p1[k] + p0[k]) / (h * h)) : Vec3f::Zero();
  }
}

struct Deviation {
  double mean = 0.0;
  double p95 = 0.0;
  double max = 0.0;
  double mean_relative = 0.0;
  double p95_relative = 0.0;
};

Deviation summarise(std::vector<double> absolute, std::vector<double> relative) {
  Deviation d;
  if (absolute.empty()) return d;
  const auto percentile = [](std::vector<double>& v, double q) {
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * double(v.size())));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  };
  for (const double x : absolute) d.mean += x;
  d.mean /= double(absolute.size());
  for (const double x : relative) d.mean_relative += x;
  d.mean_relative /= double(relative.size());
  d.max = *std::max_element(absolute.begin(), absolute.end());
  d.p95 = percentile(absolute, 0.95);
  d.p95_relative = percentile(relative, 0.95);
  return d;
}

}  // namespace

fs::path default_data_dir(const char* argv0) {
  if (const char* env = std::getenv("HAIRDEFORM_DATA")) return env;
  // data/ of the checkout the program was built from, then data/ beside any folder above the
  // executable (a build or install tree inside a checkout), then data/ in the working folder.
  std::vector<fs::path> candidates = {fs::path(HAIR_DATA_DIR)};
  std::error_code ec;
  const fs::path exe =
      fs::canonical(argv0 != nullptr ? fs::path(argv0) : fs::path("/proc/self/exe"), ec);
  for (fs::path p = exe.parent_path(); !ec && !p.empty() && p != p.root_path();
       p = p.parent_path()) {
    candidates.push_back(p / "data");
  }
  candidates.push_back(fs::current_path() / "data");
  for (const fs::path& c : candidates) {
    if (fs::is_directory(c / "tressfx_bear", ec)) return fs::weakly_canonical(c);
  }
  return candidates.front();
}

void run_real_scene(const std::string& name, const fs::path& data_dir, const std::string& out_dir,
                    int guides, bool progress) {
  const auto start = std::chrono::steady_clock::now();
  RealScene s;
  if (name == "bear") {
    s = bear_scene(data_dir);
  } else if (name == "ponytail") {
    s = ponytail_scene(data_dir);
  } else {
    throw std::invalid_argument("unknown scene '" + name + "' (scenes: default, bear, ponytail)");
  }
  if (guides > 0) s.guides = guides;
  const int frames_num = static_cast<int>(s.skin_frames.size());
  std::fprintf(stderr, "demo %s: %s; %d strands, %d points, skin %d points / %d polygons\n",
               s.name.c_str(), s.description.c_str(), s.fur.curves_num(), s.fur.points_num(),
               s.skin_rest.points_num(), s.skin_rest.faces_num());

  // prepare: bind the roots to the skin (written on the groom as skinprim / skinprimuv).
  const SkinBinding binding = bind_roots(s.fur, s.skin_rest);
  CurveSet fur = s.fur;
  write_skin_binding(binding, fur);
  // Guides: strands spread over the fur, moved with their skin triangles.
  const std::vector<int> guide_curves = spread_curves(s.fur, s.guides);
  const CurveSet guides_rest = s.fur.subset(guide_curves);
  SkinBinding guide_binding;
  for (const int c : guide_curves) {
    guide_binding.prim.push_back(binding.prim[c]);
    guide_binding.uv.push_back(binding.uv[c]);
  }
  std::vector<int> all_guides(guides_rest.curves_num());
  for (int g = 0; g < guides_rest.curves_num(); ++g) all_guides[g] = g;
  std::vector<int> all_curves(s.fur.curves_num());
  for (int c = 0; c < s.fur.curves_num(); ++c) all_curves[c] = c;

  const fs::path dir(out_dir);
  const fs::path inputs = dir / "inputs";
  const std::string fur_path = (inputs / "fur.bgeo.sc").string();
  const std::string guides_rest_path = (inputs / "guides_rest.bgeo.sc").string();
  const std::string guides_anim_path = (inputs / "guides_anim.$F4.bgeo.sc").string();
  const std::string skin_rest_path = (inputs / "skin_rest.obj").string();
  const std::string skin_anim_path =
      s.skin_anim_file.empty() ? (inputs / "skin_anim.$F4.bgeo.sc").string() : s.skin_anim_file;
  io::write_houdini(fur_path, io::from_curves(fur), io::HoudiniEncoding::BinaryCompressed);
  io::write_houdini(guides_rest_path, io::from_curves(guides_rest),
                    io::HoudiniEncoding::BinaryCompressed);
  io::write_geometry(skin_rest_path, io::from_mesh(s.skin_rest));
  std::vector<CurveSet> guides_anim;
  std::vector<Vec3f> skin_v, skin_a, guide_a;
  for (int i = 0; i < frames_num; ++i) {
    const int frame = s.first_frame + i;
    CurveSet g = guides_rest;
    skin_motion(s, static_cast<std::size_t>(i), skin_v, skin_a);
    std::vector<Vec3f> v(g.points_num());
    skin_deform_curves(guides_rest, s.skin_rest, s.skin_rest.positions(), s.skin_frames[i],
                       guide_binding, all_guides, g.positions_for_write(), skin_v, v);
    // Guide acceleration: the skin's, carried like its velocity (the triangle's rigid motion).
    guide_a.assign(g.points_num(), Vec3f::Zero());
    std::vector<Vec3f> ignored(g.points_num());
    skin_deform_curves(guides_rest, s.skin_rest, s.skin_rest.positions(), s.skin_frames[i],
                       guide_binding, all_guides, ignored, skin_a, guide_a);
    Attribute& va = g.point_attributes().add("v", AttrType::Float32, 3);
    va.set_qualifier("vector");
    va.set_values(std::vector<float>(&v[0].x(), &v[0].x() + 3 * v.size()));
    Attribute& aa = g.point_attributes().add("accel", AttrType::Float32, 3);
    aa.set_qualifier("vector");
    aa.set_values(std::vector<float>(&guide_a[0].x(), &guide_a[0].x() + 3 * guide_a.size()));
    io::write_houdini(io::expand_frame_path(guides_anim_path, frame), io::from_curves(g),
                      io::HoudiniEncoding::BinaryCompressed);
    if (s.skin_anim_file.empty()) {
      Mesh skin = s.skin_rest;
      std::copy(s.skin_frames[i].begin(), s.skin_frames[i].end(),
                skin.positions_for_write().begin());
      io::write_houdini(io::expand_frame_path(skin_anim_path, frame), io::from_mesh(skin),
                        io::HoudiniEncoding::BinaryCompressed);
    }
    guides_anim.push_back(std::move(g));
  }

  // The production run: every frame written, as `hairdeform deform` would.
  DeformJob job;
  job.groom = fur_path;
  job.guides_rest = guides_rest_path;
  job.guides_anim = guides_anim_path;
  for (int i = 0; i < frames_num; ++i) job.frames.push_back(s.first_frame + i);
  job.out = {(dir / "fur.$F4.bgeo.sc").string(), (dir / "vtk" / "fur.$F4.vtp").string()};
  job.skin_rest = skin_rest_path;
  job.skin_anim = skin_anim_path;
  job.params.fps = s.fps;
  job.params.uncaptured = UncapturedMode::Skin;
  job.report = (dir / "report.json").string();
  job.progress = progress;
  std::fprintf(stderr, "demo %s: %d guides; deforming %d frames...\n", s.name.c_str(),
               guides_rest.curves_num(), frames_num);
  run_deform(job);

  // The study: each mode against moving every strand rigidly with its own skin triangle.
  std::fprintf(stderr, "demo %s: comparing the modes with the skin-rigid fur...\n", s.name.c_str());
  std::vector<std::vector<Vec3f>> rigid(frames_num, std::vector<Vec3f>(s.fur.points_num()));
  for (int i = 0; i < frames_num; ++i) {
    skin_deform_curves(s.fur, s.skin_rest, s.skin_rest.positions(), s.skin_frames[i], binding,
                       all_curves, rigid[i]);
  }
  nlohmann::ordered_json study;
  study["scene"] = s.name;
  study["strands"] = s.fur.curves_num();
  study["guides"] = guides_rest.curves_num();
  study["frames"] = frames_num;
  study["deviation"] =
      "per strand, the largest distance of a deformed point from the same point moved rigidly with "
      "the strand's skin triangle; over all strands and frames";
  // Roots off the skin are put on it by root attachment (SPEC §5.1): their shift is part of the
  // deviation, so the shape alone (root difference removed) is reported too.
  double off_skin_max = 0.0;
  int off_skin = 0;
  const Bounds3f skin_bounds = compute_bounds(s.skin_rest.positions());
  const float skin_size = (skin_bounds.max - skin_bounds.min).norm();
  for (int c = 0; c < s.fur.curves_num(); ++c) {
    const float gap = (skin_attachment_point(s.skin_rest, s.skin_rest.positions(), binding, c) -
                       s.fur.positions()[s.fur.points(c).start])
                          .norm();
    off_skin_max = std::max(off_skin_max, double(gap));
    off_skin += gap > 0.01f * skin_size;
  }
  study["roots_off_skin"] = {{"strands_farther_than_1_percent_of_skin_size", off_skin},
                             {"max_distance", off_skin_max}};
  std::string table =
      "               whole strand                                       | shape (root difference "
      "removed)\n"
      "mode           mean       p95        max        mean/len  p95/len   | mean       p95        "
      "max        p95/len\n";
  for (const DeformMode mode :
       {DeformMode::Translate, DeformMode::SwingPinned, DeformMode::SwingSlide}) {
    Params params = job.params;
    params.mode = mode;
    const NodeSetup setup = setup_node(fur, guides_rest, &s.skin_rest, params);
    FrameWorkspace workspace;
    workspace.skip_velocity = true;
    FrameResult result;
    std::vector<double> absolute, relative, shape, shape_relative;
    std::vector<float> lengths(setup.binding.curves_num());
    for (int c = 0; c < setup.binding.curves_num(); ++c) lengths[c] = setup.binding.curve_length(c);
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double length_floor = 0.1 * lengths[lengths.size() / 2];
    for (int i = 0; i < frames_num; ++i) {
      cook_frame(setup, fur, guides_rest, guides_anim[i], &s.skin_rest, s.skin_frames[i], workspace,
                 result);
      for (std::size_t k = 0; k < setup.output_curves.size(); ++k) {
        const int c = setup.output_curves[k];
        const IndexRange out = result.deformed.points(static_cast<int>(k));
        const IndexRange pts = s.fur.points(c);
        double worst = 0.0;
        double worst_shape = 0.0;
        const Vec3f root_shift = result.deformed.positions()[out.start] - rigid[i][pts.start];
        for (int j = 0; j < pts.size; ++j) {
          const Vec3f d = result.deformed.positions()[out.start + j] - rigid[i][pts.start + j];
          worst = std::max(worst, double(d.norm()));
          worst_shape = std::max(worst_shape, double((d - root_shift).norm()));
        }
        // Relative to the strand length, floored at a tenth of the median so that near-zero strands
        // do not dominate.
        const double length = std::max(double(setup.binding.curve_length(c)), length_floor);
        absolute.push_back(worst);
        relative.push_back(length > 0 ? worst / length : 0.0);
        shape.push_back(worst_shape);
        shape_relative.push_back(length > 0 ? worst_shape / length : 0.0);
      }
    }
    const Deviation d = summarise(absolute, relative);
    const Deviation ds = summarise(shape, shape_relative);
    const std::string mode_name = mode == DeformMode::Translate     ? "translate"
                                  : mode == DeformMode::SwingPinned ? "swing_pinned"
                                                                    : "swing_slide";
    study["modes"][mode_name] = {{"mean", d.mean},
                                 {"p95", d.p95},
                                 {"max", d.max},
                                 {"mean_relative_to_length", d.mean_relative},
                                 {"p95_relative_to_length", d.p95_relative},
                                 {"captured", setup.capture_stats.captured},
                                 {"shape",
                                  {{"mean", ds.mean},
                                   {"p95", ds.p95},
                                   {"max", ds.max},
                                   {"mean_relative_to_length", ds.mean_relative},
                                   {"p95_relative_to_length", ds.p95_relative}}}};
    char line[200];
    std::snprintf(
        line, sizeof line,
        "%-14s %-10.4g %-10.4g %-10.4g %6.2f%%  %6.2f%%   | %-10.4g %-10.4g %-10.4g %6.2f%%\n",
        mode_name.c_str(), d.mean, d.p95, d.max, 100.0 * d.mean_relative, 100.0 * d.p95_relative,
        ds.mean, ds.p95, ds.max, 100.0 * ds.p95_relative);
    table += line;
  }
  const std::string study_path = (dir / "deviation.json").string();
  io::write_file_atomic(study_path, study.dump(2) + "\n");

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "demo %s: done in %.1f s. %d strands driven by %d guides over %d frames.\n"
      "Deviation from moving each strand rigidly with its skin triangle (scene units; /len: of the "
      "strand length):\n%s"
      "%d strands have roots more than 1%% of the skin size off the skin (at most %.3g); root "
      "attachment puts them on it.\n"
      "Wrote into %s:\n"
      "  inputs/            fur with skinprim/skinprimuv, rest and animated guides (v, accel), "
      "skin\n"
      "  fur.####.bgeo.sc   deformed fur (swing_slide), vtk/fur.pvd for ParaView or "
      "hairdeform-view\n"
      "  report.json        the run's report; deviation.json the table above\n"
      "Look at it: hairdeform-view --groom %s --guides-rest %s --guides-anim '%s' --frames %d-%d "
      "--skin-rest %s --skin-anim '%s'\n",
      s.name.c_str(), seconds, s.fur.curves_num(), guides_rest.curves_num(), frames_num,
      table.c_str(), off_skin, off_skin_max, out_dir.c_str(), fur_path.c_str(),
      guides_rest_path.c_str(), guides_anim_path.c_str(), s.first_frame,
      s.first_frame + frames_num - 1, skin_rest_path.c_str(), skin_anim_path.c_str());
}

}  // namespace hair::app
