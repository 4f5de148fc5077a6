#include "pipeline.h"

#include "content_hash.h"

#include <unistd.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "hair/check.h"
#include "hair/deform.h"
#include "hair/io/exr.h"
#include "hair/io/file_util.h"
#include "hair/io/frames.h"
#include "hair/io/params_io.h"
#include "hair/io/usd.h"
#include "hair/node.h"
#include "hair/velocity.h"

namespace hair::app {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::ordered_json;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Re-raises core input errors with the file they came from.
template <class Fn>
auto with_file(const std::string& path, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const InputError& e) {
    throw io::IoError(path, e.what());
  }
}

void print_warnings(const std::vector<std::string>& warnings, const std::string& context) {
  for (const std::string& w : warnings) {
    std::fprintf(stderr, "warning: %s%s\n", context.empty() ? "" : (context + ": ").c_str(),
                 w.c_str());
  }
}

/// The skin animation: per-frame mesh files or one point cache.
class SkinSource {
 public:
  SkinSource(const std::string& pattern, const Mesh* rest) : pattern_(pattern), rest_(rest) {
    if (!pattern.empty() && io::is_point_cache(pattern)) cache_ = io::read_pc2(pattern);
    if (cache_ && rest_ != nullptr && cache_->points_num != rest_->points_num()) {
      throw io::IoError(pattern, "the cache has " + std::to_string(cache_->points_num) +
                                     " points, the rest skin " +
                                     std::to_string(rest_->points_num()));
    }
  }

  /// Positions of the skin at `frame`; its point `v` into `r_velocity` when the frame's file has
  /// one (per-frame meshes only: a point cache has no velocities).
  std::vector<Vec3f> frame(int frame, std::vector<Vec3f>* r_velocity = nullptr) const {
    if (pattern_.empty()) return {};
    if (cache_) {
      const int sample =
          static_cast<int>(std::lround((float(frame) - cache_->start_frame) / cache_->sample_rate));
      if (sample < 0 || sample >= cache_->samples_num) {
        throw io::IoError(pattern_,
                          "frame " + std::to_string(frame) + " is outside the cache (frames " +
                              std::to_string(cache_->start_frame) + " to " +
                              std::to_string(cache_->start_frame +
                                             float(cache_->samples_num - 1) * cache_->sample_rate) +
                              ")");
      }
      const auto s = cache_->sample(sample);
      return {s.begin(), s.end()};
    }
    const std::string path = io::expand_frame_path(pattern_, frame);
    const Mesh mesh = io::read_mesh(path);
    if (r_velocity != nullptr) {
      r_velocity->clear();
      if (const Attribute* v = mesh.point_attributes().find("v");
          v != nullptr && v->type() == AttrType::Float32 && v->tuple_size() == 3 &&
          !v->is_array()) {
        const auto values = v->values<float>();
        r_velocity->resize(mesh.points_num());
        for (int i = 0; i < mesh.points_num(); ++i)
          (*r_velocity)[i] = Vec3f(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
      }
    }
    if (rest_ != nullptr &&
        (mesh.points_num() != rest_->points_num() || mesh.faces_num() != rest_->faces_num())) {
      throw io::IoError(path, "the animated skin has " + std::to_string(mesh.points_num()) +
                                  " points and " + std::to_string(mesh.faces_num()) +
                                  " polygons, the rest skin " +
                                  std::to_string(rest_->points_num()) + " and " +
                                  std::to_string(rest_->faces_num()));
    }
    return {mesh.positions().begin(), mesh.positions().end()};
  }

 private:
  std::string pattern_;
  const Mesh* rest_;
  std::optional<io::PointCache> cache_;
};

struct FrameInput {
  int frame = 0;
  CurveSet guides;
  std::vector<Vec3f> skin;
  std::vector<Vec3f> skin_velocity;
  double read_s = 0.0;
  std::string guides_path;
};

/// `velocity_source = frames`: the shot's frame range, the frame interval and the rest guides
/// (every neighbouring frame read must match them).
struct MotionFromFrames {
  int first = 0;
  int last = 0;
  double h = 1.0 / 24.0;
  const CurveSet* guides_rest = nullptr;
};

/// A shot's per-frame inputs: the animated guides (per-frame files, or one .usda layer sampled
/// at each frame) and the skin. `deform` and `check` read frames through it. With
/// `MotionFromFrames`, each frame's guides get `v` and `accel` from their positions on the
/// neighbouring frames (SPEC §6), read once each and kept while later frames need them.
class FrameSource {
 public:
  FrameSource(const std::string& guides_anim, std::size_t frames_num, const std::string& skin_anim,
              const Mesh* skin_rest, std::optional<MotionFromFrames> motion = {})
      : guides_anim_(guides_anim), skin_(skin_anim, skin_rest), motion_(motion) {
    if (!io::has_frame_token(guides_anim) && io::format_suffix(guides_anim) == ".usda") {
      guides_layer_.emplace(guides_anim);
    }
    if (!io::has_frame_token(guides_anim) && !guides_layer_ && frames_num > 1) {
      throw std::invalid_argument("--guides-anim '" + guides_anim +
                                  "' has no frame token but --frames names " +
                                  std::to_string(frames_num) + " frames");
    }
  }

  /// The guides' file of `frame` (the pattern expanded, or the layer's name).
  std::string guides_path(int frame) const {
    return io::has_frame_token(guides_anim_) ? io::expand_frame_path(guides_anim_, frame)
                                             : guides_anim_;
  }

  FrameInput load(int frame) const {
    const auto start = Clock::now();
    FrameInput in;
    in.frame = frame;
    in.guides_path = guides_path(frame);
    in.guides = read_guides(frame);
    in.skin = skin_.frame(frame, &in.skin_velocity);
    if (motion_) add_motion_from_frames(in);
    in.read_s = seconds_since(start);
    return in;
  }

 private:
  CurveSet read_guides(int frame) const {
    io::Warnings w;
    const std::string path = guides_path(frame);
    return guides_layer_ ? io::to_curves(guides_layer_->geometry(frame, &w), path, &w)
                         : io::read_curves(path, &w);
  }

  /// The guides' points of `frame`: `current` when it is that frame, else read (once).
  const std::vector<Vec3f>& positions_at(int frame, const FrameInput& current) const {
    if (frame == current.frame) {
      const auto p = current.guides.positions();
      return positions_[frame] = std::vector<Vec3f>(p.begin(), p.end());
    }
    if (const auto it = positions_.find(frame); it != positions_.end()) return it->second;
    const CurveSet guides = read_guides(frame);
    with_file(guides_path(frame), [&] {
      check_guides_anim(*motion_->guides_rest, guides);
      return 0;
    });
    const auto p = guides.positions();
    return positions_[frame] = std::vector<Vec3f>(p.begin(), p.end());
  }

  void add_motion_from_frames(FrameInput& in) const {
    const MotionFromFrames& m = *motion_;
    const int frame = in.frame;
    with_file(in.guides_path, [&] {
      check_guides_anim(*m.guides_rest, in.guides);
      return 0;
    });
    // Centred inside the shot, one-sided only at its ends; two frames: the line through them.
    const int f0 = m.last - m.first == 1 ? m.first : std::clamp(frame - 1, m.first, m.last - 2);
    const std::vector<Vec3f>& p0 = positions_at(f0, in);
    const std::vector<Vec3f>& p1 = positions_at(f0 + 1, in);
    const std::vector<Vec3f> none;
    const std::vector<Vec3f>& p2 = m.last - m.first == 1 ? none : positions_at(f0 + 2, in);
    const std::size_t n = p0.size();
    std::vector<Vec3f> v(n), accel(n);
    motion_from_positions(p0, p1, p2, frame - f0, m.h, v, accel);
    AttributeSet& points = in.guides.point_attributes();
    for (const auto& [name, values] : {std::pair{"v", &v}, {"accel", &accel}}) {
      points.remove(name);
      Attribute& a = points.add(name, AttrType::Float32, 3);
      a.set_qualifier("vector");
      std::vector<float> flat(3 * n);
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) flat[3 * i + k] = (*values)[i][k];
      a.set_values(std::move(flat));
    }
    // Frames before the next one's window are not needed again.
    for (auto it = positions_.begin(); it != positions_.end() && it->first < frame - 1;)
      it = positions_.erase(it);
  }

  std::string guides_anim_;
  std::optional<io::UsdLayer> guides_layer_;
  SkinSource skin_;
  std::optional<MotionFromFrames> motion_;
  /// Guide points of the frames read lately (loads run one at a time).
  mutable std::map<int, std::vector<Vec3f>> positions_;
};

ordered_json capture_json(const NodeSetup& setup, double seconds) {
  const CaptureStats& s = setup.capture_stats;
  return {{"seconds", seconds},
          {"curves", s.curves},
          {"captured", s.captured},
          {"uncaptured", {{"degenerate", s.degenerate}, {"no_candidate", s.no_candidate}}},
          {"per_iteration", s.per_iteration},
          {"guides_per_curve", s.guides_per_curve},
          {"from_attributes", s.from_attributes}};
}

/// Bytes this process has read from files and pipes so far (`rchar` of /proc/self/io: page-cache
/// hits included, so a farm's I/O is counted whatever the cache holds); null where there is none.
ordered_json bytes_read_so_far() {
  std::ifstream io("/proc/self/io");
  std::string key;
  unsigned long long value = 0;
  while (io >> key >> value) {
    if (key == "rchar:") return value;
  }
  return nullptr;
}

ordered_json params_json(const Params& params) {
  return ordered_json::parse(io::params_to_json(params));
}

void write_report(const std::string& path, ordered_json report) {
  io::write_file_atomic(path, report.dump(2) + "\n");
}

void write_curves(const std::string& path, const CurveSet& curves, double time,
                  std::vector<std::string>& r_warnings) {
  io::write_geometry(path, io::from_curves(curves), &r_warnings, time);
}

/// The preview as an EXR: RGBA (half), Z, forward.u/v and backward.u/v (float), camera header.
io::ExrImage preview_exr(const viewer::PreviewImage& image, int frame, double fps) {
  io::ExrImage exr;
  exr.width = image.width;
  exr.height = image.height;
  const std::size_t pixels = static_cast<std::size_t>(image.width) * image.height;
  const auto channel = [&](const char* name, const std::vector<float>& source, int stride,
                           int offset, bool half) {
    io::ExrChannel c{name, std::vector<float>(pixels), half};
    for (std::size_t i = 0; i < pixels; ++i) c.values[i] = source[i * stride + offset];
    exr.channels.push_back(std::move(c));
  };
  channel("R", image.rgba, 4, 0, true);
  channel("G", image.rgba, 4, 1, true);
  channel("B", image.rgba, 4, 2, true);
  channel("A", image.rgba, 4, 3, true);
  channel("Z", image.depth, 1, 0, false);
  channel("forward.u", image.forward, 2, 0, false);
  channel("forward.v", image.forward, 2, 1, false);
  channel("backward.u", image.backward, 2, 0, false);
  channel("backward.v", image.backward, 2, 1, false);
  // OpenEXR's matrices act on row vectors (p' = p M): the transposes.
  exr.world_to_camera = image.world_to_camera.transpose().cast<float>();
  exr.world_to_ndc = image.world_to_ndc.transpose().cast<float>();
  exr.frames_per_second = fps;
  exr.ints.push_back({"hairdeform:frame", frame});
  exr.floats.push_back({"hairdeform:fov", image.camera.fov});
  const auto vec = [](const Vec3f& v) {
    char text[96];
    std::snprintf(text, sizeof text, "%.9g %.9g %.9g", v.x(), v.y(), v.z());
    return std::string(text);
  };
  exr.strings.push_back({"hairdeform:cameraEye", vec(image.camera.eye)});
  exr.strings.push_back({"hairdeform:cameraTarget", vec(image.camera.target)});
  exr.strings.push_back({"hairdeform:cameraUp", vec(image.camera.up)});
  exr.strings.push_back(
      {"hairdeform:motionVectors",
       "forward.u/v: pixels to where the curve is one frame later, backward.u/v: one frame "
       "earlier; u right, v up; from the transferred v and accel"});
  exr.strings.push_back(
      {"hairdeform:depth", "Z: distance along the camera axis, +inf where there is no curve"});
  return exr;
}

/// A point attribute of 3 floats as positions-like span (empty when absent).
std::span<const Vec3f> vector_attribute(const CurveSet& curves, const char* name) {
  const Attribute* a = curves.point_attributes().find(name);
  if (a == nullptr || a->type() != AttrType::Float32 || a->tuple_size() != 3 || a->is_array())
    return {};
  return {reinterpret_cast<const Vec3f*>(a->values<float>().data()),
          static_cast<std::size_t>(a->size())};
}

}  // namespace

OutputSink::OutputSink(std::string pattern, std::size_t frames_num, const io::UsdOptions& usd)
    : pattern_(std::move(pattern)), sequence_(io::has_frame_token(pattern_)), usd_(usd) {
  if (!sequence_ && frames_num > 1) {
    if (io::format_suffix(pattern_) != ".usda") {
      throw std::invalid_argument(
          "output '" + pattern_ + "' has no frame token ($F, $F4 or ####) for " +
          std::to_string(frames_num) + " frames; only a .usda layer holds a whole sequence");
    }
    layer_.emplace(pattern_, usd_);
  }
}

OutputSink::~OutputSink() = default;

void OutputSink::write(const io::Geometry& geometry, int frame, double time,
                       std::vector<std::string>& r_warnings) {
  if (layer_) {
    layer_->add_frame(geometry, frame, &r_warnings);
    return;
  }
  const std::string path = frame_path(frame);
  const std::string suffix = io::format_suffix(path);
  if (suffix == ".usda") {
    if (sequence_) {  // one frame's file, time-sampled at its frame (usable as a value clip)
      io::UsdSequenceWriter one(path, usd_);
      one.add_frame(geometry, frame, &r_warnings);
      one.finish();
    } else {
      io::write_usda(path, geometry, usd_, &r_warnings);
    }
    return;
  }
  io::write_geometry(path, geometry, &r_warnings, time);
  if (suffix == ".vtp" && sequence_)
    collection_.push_back({time, std::filesystem::path(path).filename().string()});
}

std::string OutputSink::frame_path(int frame) const {
  return sequence_ ? io::expand_frame_path(pattern_, frame) : pattern_;
}

void OutputSink::add_existing(int frame, double time) {
  const std::string path = frame_path(frame);
  if (io::format_suffix(path) == ".vtp" && sequence_)
    collection_.push_back({time, std::filesystem::path(path).filename().string()});
}

void OutputSink::finish() {
  if (layer_) layer_->finish();
  // Frame order, whichever frames were written and which were found (--skip-existing).
  std::stable_sort(collection_.begin(), collection_.end(),
                   [](const io::PvdEntry& a, const io::PvdEntry& b) { return a.time < b.time; });
  if (!collection_.empty()) io::write_pvd(io::collection_path_for(pattern_), collection_);
}

void run_deform(const DeformJob& job) {
  const auto total_start = Clock::now();
  std::vector<std::string> warnings;
  io::UsdOptions usd = job.usd;
  usd.fps = job.params.fps;
  std::vector<std::unique_ptr<OutputSink>> outputs;
  for (const std::string& pattern : job.out)
    outputs.push_back(std::make_unique<OutputSink>(pattern, job.frames.size(), usd));
  std::unique_ptr<OutputSink> uncaptured_output;
  if (!job.uncaptured_out.empty())
    uncaptured_output = std::make_unique<OutputSink>(job.uncaptured_out, job.frames.size(), usd);
  std::unique_ptr<OutputSink> debug_output;
  if (!job.debug_out.empty() && job.params.debug != DebugMode::None) {
    debug_output = std::make_unique<OutputSink>(job.debug_out, job.frames.size(), usd);
  }
  const auto path_for = [&](const std::string& pattern, int frame) {
    return io::has_frame_token(pattern) ? io::expand_frame_path(pattern, frame) : pattern;
  };
  // --skip-existing: the frames whose every file is there are not cooked again.
  std::vector<int> frames = job.frames;
  std::vector<int> skipped;
  if (job.skip_existing) {
    std::vector<OutputSink*> sinks;
    for (const auto& output : outputs) sinks.push_back(output.get());
    if (uncaptured_output) sinks.push_back(uncaptured_output.get());
    if (debug_output) sinks.push_back(debug_output.get());
    for (const OutputSink* sink : sinks) {
      if (sink->holds_whole_run())
        throw std::invalid_argument("--skip-existing: output '" + sink->frame_path(0) +
                                    "' holds the whole run in one layer; give it a frame token");
    }
    frames.clear();
    for (const int frame : job.frames) {
      bool done = job.render.empty() || std::filesystem::exists(path_for(job.render, frame));
      for (const OutputSink* sink : sinks)
        done = done && std::filesystem::exists(sink->frame_path(frame));
      if (!done) {
        frames.push_back(frame);
        continue;
      }
      skipped.push_back(frame);
      for (OutputSink* sink : sinks) sink->add_existing(frame, frame / job.params.fps);
    }
    if (!skipped.empty()) {
      std::fprintf(stderr, "hairdeform: skipping %zu of %zu frames (their outputs exist): %s\n",
                   skipped.size(), job.frames.size(), io::frame_list_text(skipped).c_str());
    }
  }
  if (frames.empty()) {
    // Nothing to cook: no rest data is read, no capture run; the collections are rewritten.
    for (const auto& output : outputs) output->finish();
    if (uncaptured_output) uncaptured_output->finish();
    if (debug_output) debug_output->finish();
    if (!job.report.empty()) {
      ordered_json report;
      report["version"] = HAIR_VERSION;
      report["params"] = params_json(job.params);
      report["capture"] = nullptr;
      report["frames"] = ordered_json::array();
      report["skipped_frames"] = skipped;
      report["warnings"] = ordered_json::array();
      report["seconds"] = seconds_since(total_start);
      report["read_bytes"] = bytes_read_so_far();
      write_report(job.report, report);
    }
    return;
  }
  io::Warnings io_warnings;
  const CurveSet groom = io::read_curves(job.groom, &io_warnings);
  const CurveSet guides_rest = io::read_curves(job.guides_rest, &io_warnings);
  std::optional<Mesh> skin_rest;
  if (!job.skin_rest.empty()) {
    if (job.skin_anim.empty()) throw std::invalid_argument("--skin-rest needs --skin-anim");
    skin_rest = io::read_mesh(job.skin_rest, &io_warnings);
  } else if (!job.skin_anim.empty()) {
    throw std::invalid_argument("--skin-anim needs --skin-rest");
  }
  print_warnings(io_warnings, "");
  warnings.insert(warnings.end(), io_warnings.begin(), io_warnings.end());

  const auto capture_start = Clock::now();
  const NodeSetup setup = [&] {
    try {
      return setup_node(groom, guides_rest, skin_rest ? &*skin_rest : nullptr, job.params);
    } catch (const InputError& e) {
      // Binding the skin reports about the skin; everything else setup checks is the groom's.
      throw io::IoError(e.input() == InputError::Input::Skin ? job.skin_rest : job.groom, e.what());
    } catch (const std::bad_alloc&) {
      throw std::runtime_error(out_of_memory("capturing the groom (" +
                                             std::to_string(groom.curves_num()) + " curves, " +
                                             std::to_string(groom.points_num()) + " points)"));
    }
  }();
  const double capture_s = seconds_since(capture_start);
  print_warnings(setup.warnings, job.groom);
  warnings.insert(warnings.end(), setup.warnings.begin(), setup.warnings.end());
  std::optional<MotionFromFrames> motion;
  if (job.params.velocity_source == VelocitySource::Frames) {
    const auto [low, high] = std::minmax_element(job.frames.begin(), job.frames.end());
    const auto [first, last] = job.shot.value_or(std::pair{*low, *high});
    if (last <= first) {
      throw std::invalid_argument(
          "velocity_source = frames needs a shot of at least 2 frames (--shot-frames A-B)");
    }
    if (*low < first || *high > last) {
      throw std::invalid_argument("--frames reaches outside --shot-frames " +
                                  std::to_string(first) + "-" + std::to_string(last));
    }
    motion = MotionFromFrames{first, last, 1.0 / job.params.fps, &guides_rest};
  }
  const FrameSource source(job.guides_anim, job.frames.size(), job.skin_anim,
                           skin_rest ? &*skin_rest : nullptr, motion);

  ordered_json report;
  report["version"] = HAIR_VERSION;
  // Which compiled blend ran (all give the same bits; the timings depend on it).
  report["blend_kernel"] = blend_kernel_name();
  report["params"] = params_json(job.params);
  report["capture"] = capture_json(setup, capture_s);
  report["groom"] = {{"curves", groom.curves_num()}, {"points", groom.points_num()}};
  // Start-up: reading the rest data and setting up, before the first frame is read.
  report["startup_s"] = seconds_since(total_start);
  report["frames"] = ordered_json::array();
  if (job.skip_existing) report["skipped_frames"] = skipped;
  report["velocity"] = "none";

  const auto load = [&](int frame) { return source.load(frame); };

  FrameResult results[2];
  FrameWorkspace workspace;
  // Reading the next frame and writing the last one overlap with compute, each on a thread of
  // its own; with one thread allowed (--threads 1) they run in turn on this thread instead.
  const std::launch policy =
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) == 1
          ? std::launch::deferred
          : std::launch::async;
  std::future<FrameInput> next = std::async(policy, load, frames.front());
  // A write's duration and the warnings of its writers (reported once each, not every frame).
  struct Written {
    double seconds = 0.0;
    std::vector<std::string> warnings;
  };
  std::future<Written> writing;
  std::set<std::string> write_warnings_seen;
  ordered_json* pending_frame = nullptr;
  const auto finish_write = [&] {
    if (writing.valid()) {
      const Written written = writing.get();
      if (pending_frame != nullptr) (*pending_frame)["write_s"] = written.seconds;
      for (const std::string& w : written.warnings) {
        if (write_warnings_seen.insert(w).second) {
          print_warnings({w}, "");
          warnings.push_back(w);
        }
      }
    }
  };
  std::optional<viewer::PreviewRenderer> renderer;
  if (!job.render.empty()) {
    if (job.frames.size() > 1 && !io::has_frame_token(job.render)) {
      throw std::invalid_argument("--render '" + job.render + "' needs a frame token for " +
                                  std::to_string(job.frames.size()) + " frames");
    }
    try {
      renderer.emplace(job.render_width, job.render_height, job.camera);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string("--render: ") + e.what());
    }
  }
  std::size_t points_done = 0;
  // Each frame's wall time: from the end of the previous iteration (or of the set-up) to the end
  // of its own, which waits for its input, cooks it, waits for the previous frame's write and
  // starts its own. In steady state it is the slowest of reading, cooking and writing.
  Clock::time_point iteration_end = Clock::now();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameInput input;
    try {
      input = next.get();
    } catch (...) {
      finish_write();
      throw;
    }
    if (i + 1 < frames.size()) next = std::async(policy, load, frames[i + 1]);
    FrameResult& result = results[i % 2];
    // The buffer about to be filled was last used by the write two frames back: done by now.
    try {
      with_file(input.guides_path, [&] {
        cook_frame(setup, groom, guides_rest, input.guides, skin_rest ? &*skin_rest : nullptr,
                   input.skin, workspace, result, input.skin_velocity);
        return 0;
      });
    } catch (const std::bad_alloc&) {
      finish_write();
      if (next.valid() && policy == std::launch::async) next.wait();
      throw std::runtime_error(out_of_memory("cooking frame " + std::to_string(input.frame)));
    } catch (...) {
      finish_write();
      if (next.valid() && policy == std::launch::async) next.wait();
      throw;
    }
    finish_write();
    const int frame = input.frame;
    report["frames"].push_back({{"frame", frame},
                                {"read_s", input.read_s},
                                {"deform_s", result.stats.deform_s},
                                {"velocity_s", result.stats.velocity_s},
                                {"write_s", 0.0},
                                {"max_segment_error", result.stats.max_segment_error},
                                {"max_tightening_move", result.stats.max_tightening_move}});
    pending_frame = &report["frames"].back();
    // One reconstruction for the run (cook_frame refuses a sequence that changes it).
    if (i == 0) report["velocity"] = velocity_mode_name(result.velocity);
    print_warnings(result.warnings, "frame " + std::to_string(frame));
    for (const std::string& w : result.warnings)
      warnings.push_back("frame " + std::to_string(frame) + ": " + w);
    const double time = frame / job.params.fps;
    // Rendering stays on this thread (the GL context is bound to it); the EXR is written with
    // the other outputs.
    std::shared_ptr<viewer::PreviewImage> preview;
    if (renderer) {
      preview = std::make_shared<viewer::PreviewImage>(
          renderer->render(result.deformed, vector_attribute(result.deformed, "v"),
                           vector_attribute(result.deformed, "accel"), job.params.fps));
    }
    writing = std::async(policy, [&, frame, time, preview, &result = result]() -> Written {
      const auto start = Clock::now();
      // One conversion per frame, shared by every output format.
      const io::Geometry deformed = [&] {
        try {
          return io::from_curves(result.deformed);
        } catch (const std::bad_alloc&) {
          throw std::runtime_error(
              out_of_memory("converting frame " + std::to_string(frame) + " for writing"));
        }
      }();
      // The files of a frame are written side by side (each sink is its own; most of a
      // writer's time is one thread's: VTK's compression, the copy into the page cache), each
      // with its own warnings, gathered in the order of the outputs.
      std::vector<std::function<void(std::vector<std::string>&)>> writes;
      for (const auto& output : outputs) {
        writes.emplace_back([&, sink = output.get()](std::vector<std::string>& w) {
          sink->write(deformed, frame, time, w);
        });
      }
      if (uncaptured_output) {
        writes.emplace_back([&](std::vector<std::string>& w) {
          uncaptured_output->write(io::from_curves(result.uncaptured), frame, time, w);
        });
      }
      if (debug_output) {
        writes.emplace_back([&](std::vector<std::string>& w) {
          debug_output->write(io::from_curves(result.debug), frame, time, w);
        });
      }
      if (preview) {
        writes.emplace_back([&](std::vector<std::string>&) {
          io::write_exr(path_for(job.render, frame), preview_exr(*preview, frame, job.params.fps));
        });
      }
      std::vector<std::vector<std::string>> warnings_of(writes.size());
      // (A parallel loop, not a task_group: out of memory, task_group::run can fail after it
      // counted the task it did not start, and its wait then never ends.)
      if (writes.size() == 1) {
        writes[0](warnings_of[0]);
      } else {
        tbb::parallel_for(std::size_t{0}, writes.size(), std::size_t{1},
                          [&](std::size_t k) { writes[k](warnings_of[k]); });
      }
      std::vector<std::string> w;
      for (auto& each : warnings_of) w.insert(w.end(), each.begin(), each.end());
      return Written{seconds_since(start), std::move(w)};
    });
    (*pending_frame)["wall_s"] = seconds_since(iteration_end);
    iteration_end = Clock::now();
    points_done += groom.points_num();
    if (job.progress) {
      const double elapsed = seconds_since(total_start);
      const double per_frame = elapsed / double(i + 1);
      std::fprintf(stderr, "\rframe %d (%zu/%zu)  %.2fM curves/s  ETA %.0fs   ", frame, i + 1,
                   frames.size(), groom.curves_num() / std::max(result.stats.deform_s, 1e-9) * 1e-6,
                   per_frame * double(frames.size() - i - 1));
      std::fflush(stderr);
    }
  }
  finish_write();
  if (job.progress) std::fprintf(stderr, "\n");
  for (const auto& output : outputs) output->finish();
  if (uncaptured_output) uncaptured_output->finish();
  if (debug_output) debug_output->finish();
  report["warnings"] = warnings;
  report["seconds"] = seconds_since(total_start);
  report["read_bytes"] = bytes_read_so_far();
  if (!job.report.empty()) write_report(job.report, report);
}

namespace {

/// Throws io::IoError naming `path` and the first point whose `what` is not finite.
void check_finite(std::span<const float> values, int tuple, const std::string& path,
                  const char* what) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw io::IoError(path, "point " + std::to_string(i / std::size_t(tuple)) + ": non-finite " +
                                  what + " (" + std::to_string(values[i]) + ")");
    }
  }
}

void check_finite_points(std::span<const Vec3f> points, const std::string& path) {
  check_finite({points.data()->data(), points.size() * 3}, 3, path, "P");
}

/// The curves' P, and `v` / `accel` when present, finite (else io::IoError naming `path`).
void check_finite_curves(const CurveSet& curves, const std::string& path) {
  check_finite_points(curves.positions(), path);
  for (const char* name : {"v", "accel"}) {
    const Attribute* a = curves.point_attributes().find(name);
    if (a != nullptr && a->type() == AttrType::Float32 && !a->is_array())
      check_finite(a->values<float>(), a->tuple_size(), path, name);
  }
}

}  // namespace

void run_check(const CheckJob& job) {
  const auto start = Clock::now();
  ordered_json report;
  report["version"] = HAIR_VERSION;
  report["frames"] = job.frames;
  report["frames_checked"] = 0;
  std::optional<int> current;
  try {
    io::Warnings warnings;
    if (!job.groom.empty()) {
      const CurveSet groom = io::read_curves(job.groom, &warnings);
      check_finite_curves(groom, job.groom);
      report["groom"] = {{"curves", groom.curves_num()}, {"points", groom.points_num()}};
    }
    const CurveSet guides_rest = io::read_curves(job.guides_rest, &warnings);
    check_finite_curves(guides_rest, job.guides_rest);
    report["guides"] = {{"curves", guides_rest.curves_num()}, {"points", guides_rest.points_num()}};
    std::optional<Mesh> skin_rest;
    if (!job.skin_rest.empty()) {
      if (job.skin_anim.empty()) throw std::invalid_argument("--skin-rest needs --skin-anim");
      skin_rest = io::read_mesh(job.skin_rest, &warnings);
      check_finite_points(skin_rest->positions(), job.skin_rest);
      report["skin"] = {{"points", skin_rest->points_num()}, {"faces", skin_rest->faces_num()}};
    } else if (!job.skin_anim.empty()) {
      throw std::invalid_argument("--skin-anim needs --skin-rest");
    }
    const FrameSource source(job.guides_anim, job.frames.size(), job.skin_anim,
                             skin_rest ? &*skin_rest : nullptr);
    // Whether the first frame's guides carry `v` / `accel`: every frame must say the same.
    std::optional<std::pair<bool, bool>> motion;
    int first = 0;
    for (const int frame : job.frames) {
      current = frame;
      const FrameInput in = source.load(frame);
      with_file(in.guides_path, [&] {
        check_guides_anim(guides_rest, in.guides);
        return 0;
      });
      check_finite_curves(in.guides, in.guides_path);
      if (!in.skin.empty()) {
        const bool per_frame = io::has_frame_token(job.skin_anim);
        check_finite_points(
            in.skin, per_frame ? io::expand_frame_path(job.skin_anim, frame) : job.skin_anim);
      }
      const std::pair<bool, bool> has{in.guides.point_attributes().contains("v"),
                                      in.guides.point_attributes().contains("accel")};
      if (!motion) {
        motion = has;
        first = frame;
      }
      for (const auto& [name, here, there] :
           {std::tuple{"v", has.first, motion->first}, {"accel", has.second, motion->second}}) {
        if (here != there) {
          throw io::IoError(in.guides_path, std::string(here ? "has point '" : "has no point '") +
                                                name + "' but frame " + std::to_string(first) +
                                                (here ? " has none" : " has it") +
                                                ": give every frame the same attributes");
        }
      }
      report["frames_checked"] = report["frames_checked"].get<int>() + 1;
    }
    report["velocity"] = !motion || !motion->first ? "none" : motion->second ? "v and accel" : "v";
    report["warnings"] = warnings;
  } catch (const std::exception& e) {
    report["ok"] = false;
    report["bad_frame"] = current ? ordered_json(*current) : ordered_json(nullptr);
    report["error"] = e.what();
    report["seconds"] = seconds_since(start);
    report["read_bytes"] = bytes_read_so_far();
    if (!job.report.empty()) write_report(job.report, report);
    throw;
  }
  report["ok"] = true;
  report["seconds"] = seconds_since(start);
  report["read_bytes"] = bytes_read_so_far();
  if (!job.report.empty()) write_report(job.report, report);
}

void run_capture(const std::string& groom_path, const std::string& guides_path,
                 const std::string& out, const Params& params, const std::string& report_path) {
  const auto total_start = Clock::now();
  io::Warnings warnings;
  CurveSet groom = io::read_curves(groom_path, &warnings);
  const CurveSet guides = io::read_curves(guides_path, &warnings);
  print_warnings(warnings, "");
  const auto start = Clock::now();
  const NodeSetup setup =
      with_file(groom_path, [&] { return setup_node(groom, guides, nullptr, params); });
  const double seconds = seconds_since(start);
  print_warnings(setup.warnings, groom_path);
  CurveSet annotated = groom;
  if (!annotated.curve_attributes().contains("id")) {
    Attribute& id = annotated.curve_attributes().add("id", AttrType::Int32, 1);
    for (int c = 0; c < annotated.curves_num(); ++c) id.values_for_write<std::int32_t>()[c] = c;
  }
  write_capture_attributes(setup.capture, annotated);
  std::vector<std::string> w;
  write_curves(out, annotated, 0.0, w);
  print_warnings(w, "");
  const CaptureStats& s = setup.capture_stats;
  std::fprintf(
      stderr,
      "captured %d of %d curves in %.3f s (%d degenerate, %d without a candidate); wrote %s\n",
      s.captured, s.curves, seconds, s.degenerate, s.no_candidate, out.c_str());
  if (!report_path.empty()) {
    ordered_json report;
    report["version"] = HAIR_VERSION;
    report["params"] = params_json(params);
    report["capture"] = capture_json(setup, seconds);
    std::vector<std::string> all = warnings;
    all.insert(all.end(), setup.warnings.begin(), setup.warnings.end());
    report["warnings"] = all;
    report["seconds"] = seconds_since(total_start);
    report["read_bytes"] = bytes_read_so_far();
    write_report(report_path, report);
  }
}

void run_assemble(const AssembleJob& job) {
  if (!job.in.empty()) {
    if (job.out.empty()) throw std::invalid_argument("assemble: --in needs --out");
    if (!io::has_frame_token(job.in))
      throw std::invalid_argument("assemble: --in '" + job.in + "' has no frame token");
    const std::string in_suffix = io::format_suffix(job.in);
    const std::string out_suffix = io::format_suffix(job.out);
    if (in_suffix == ".usda" && out_suffix == ".usda") {
      // The layer a single run writes: each frame's samples, read back, in frame order.
      io::UsdSequenceWriter layer(job.out, job.usd);
      for (const int frame : job.frames) {
        const std::string path = io::expand_frame_path(job.in, frame);
        io::Warnings w;
        layer.add_frame(io::UsdLayer(path).geometry(double(frame), &w), frame, &w);
        print_warnings(w, path);
      }
      layer.finish();
    } else if (in_suffix == ".vtp" && out_suffix == ".pvd") {
      std::vector<io::PvdEntry> entries;
      for (const int frame : job.frames) {
        const std::filesystem::path path = io::expand_frame_path(job.in, frame);
        if (!std::filesystem::exists(path)) throw io::IoError(path, "no such file");
        entries.push_back({frame / job.usd.fps, path.filename().string()});
      }
      io::write_pvd(job.out, entries);
    } else {
      throw std::invalid_argument("assemble: --in '" + job.in + "' to --out '" + job.out +
                                  "': per-frame .usda to one .usda layer, or .vtp to a .pvd");
    }
  }
  if (!job.reports.empty()) {
    if (job.report_out.empty()) throw std::invalid_argument("assemble: --reports needs --report");
    // One shot report: the first chunk's header (version, parameters, capture), every chunk's
    // frames in frame order, their warnings and skipped frames, and the chunks' seconds.
    ordered_json shot;
    std::vector<ordered_json> frames;
    std::vector<std::string> warnings;
    std::vector<int> skipped;
    double seconds = 0.0;
    ordered_json runs = ordered_json::array();
    std::uint64_t read_bytes = 0;
    bool read_bytes_known = true;
    for (const std::string& path : job.reports) {
      ordered_json chunk;
      std::ifstream file(path);
      if (!file) throw io::IoError(path, "no such file");
      try {
        chunk = ordered_json::parse(file);
      } catch (const ordered_json::exception& e) {
        throw io::IoError(path, "not a report: " + io::describe_json_error(e.what()));
      }
      if (!chunk.is_object() || !chunk.contains("frames"))
        throw io::IoError(path, "not a deform report (no 'frames')");
      if (shot.empty()) {
        for (const char* key : {"version", "blend_kernel", "params", "capture", "velocity"})
          if (chunk.contains(key)) shot[key] = chunk[key];
      } else if (chunk.contains("params") && chunk["params"] != shot["params"]) {
        throw io::IoError(path, "its parameters differ from " + job.reports.front() + "'s");
      }
      if (shot["capture"].is_null() && chunk.contains("capture"))
        shot["capture"] = chunk["capture"];
      for (const auto& f : chunk["frames"]) frames.push_back(f);
      for (const auto& w : chunk.value("warnings", ordered_json::array())) warnings.push_back(w);
      for (const auto& f : chunk.value("skipped_frames", ordered_json::array()))
        skipped.push_back(f);
      seconds += chunk.value("seconds", 0.0);
      std::vector<int> chunk_frames;
      for (const auto& f : chunk["frames"]) chunk_frames.push_back(f.value("frame", 0));
      const ordered_json chunk_read = chunk.value("read_bytes", ordered_json(nullptr));
      runs.push_back({{"report", path},
                      {"frames", io::frame_list_text(chunk_frames)},
                      {"startup_s", chunk.value("startup_s", ordered_json(nullptr))},
                      {"seconds", chunk.value("seconds", 0.0)},
                      {"read_bytes", chunk_read}});
      read_bytes_known = read_bytes_known && chunk_read.is_number_unsigned();
      if (read_bytes_known) read_bytes += chunk_read.get<std::uint64_t>();
    }
    std::stable_sort(frames.begin(), frames.end(),
                     [](const ordered_json& a, const ordered_json& b) {
                       return a["frame"].get<int>() < b["frame"].get<int>();
                     });
    for (std::size_t i = 1; i < frames.size(); ++i) {
      if (frames[i]["frame"] == frames[i - 1]["frame"])
        throw io::IoError(job.report_out,
                          "frame " + frames[i]["frame"].dump() + " is in two of the chunk reports");
    }
    std::sort(skipped.begin(), skipped.end());
    shot["frames"] = frames;
    shot["skipped_frames"] = skipped;
    shot["warnings"] = warnings;
    shot["chunks"] = job.reports.size();
    shot["chunk_seconds"] = seconds;
    shot["read_bytes"] = read_bytes_known ? ordered_json(read_bytes) : ordered_json(nullptr);
    shot["chunk_runs"] = runs;
    write_report(job.report_out, shot);
  }
}

std::filesystem::path capture_cache_path(const std::filesystem::path& dir, const std::string& groom,
                                         const std::string& guides_rest, const Params& params) {
  ContentHash hash;
  hash.add_text("hairdeform capture");
  hash.add_text(HAIR_VERSION);
  hash.add_text(io::params_to_json(params));
  hash.add_file(groom);
  hash.add_file(guides_rest);
  return dir / ("capture-" + hash.hex() + ".bgeo.sc");
}

void run_prepare(const std::string& groom_path, const std::string& skin_path,
                 const std::string& out) {
  io::Warnings warnings;
  CurveSet groom = io::read_curves(groom_path, &warnings);
  const Mesh skin = io::read_mesh(skin_path, &warnings);
  print_warnings(warnings, "");
  const SkinBinding binding = with_file(skin_path, [&] { return bind_roots(groom, skin); });
  write_skin_binding(binding, groom);
  std::vector<std::string> w;
  write_curves(out, groom, 0.0, w);
  print_warnings(w, "");
  double worst = 0.0;
  for (int c = 0; c < groom.curves_num(); ++c) {
    if (groom.points(c).size == 0) continue;
    worst = std::max(worst, double((skin_attachment_point(skin, skin.positions(), binding, c) -
                                    groom.positions()[groom.points(c).start])
                                       .norm()));
  }
  std::fprintf(stderr, "bound %d roots to %s (largest root-to-skin distance %.4g); wrote %s\n",
               groom.curves_num(), skin_path.c_str(), worst, out.c_str());
}

}  // namespace hair::app
