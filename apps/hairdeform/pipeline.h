// The frame pipeline behind `hairdeform deform` and `hairdeform demo`: read the rest inputs,
// set the node up once, then per frame read the animated guides (and skin), cook, and write
// every output, overlapping reading and writing with compute.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hair/curves.h"
#include "hair/io/formats.h"
#include "hair/io/usd.h"
#include "hair/mesh.h"
#include "hair/params.h"
#include "hair/viewer/preview.h"

namespace hair::app {

struct DeformJob {
  std::string groom;
  std::string guides_rest;
  /// Pattern with a frame token (or a single file for one frame).
  std::string guides_anim;
  std::vector<int> frames;
  /// Output patterns for the deformed curves (one or more formats).
  std::vector<std::string> out;
  std::string uncaptured_out;
  std::string debug_out;
  std::string skin_rest;
  /// Pattern, or a .pc2 point cache.
  std::string skin_anim;
  Params params;
  std::string report;
  bool progress = false;
  /// Skip the frames whose every output file exists (outputs are written atomically, so an
  /// existing file is a finished one): a retried farm chunk redoes only what is missing.
  bool skip_existing = false;
  /// The shot's first and last frame (`--shot-frames`), for `velocity_source = frames`: only
  /// there are the differences one-sided. Unset: the first and last of `frames`.
  std::optional<std::pair<int, int>> shot;
  /// Stage settings of .usda outputs (fps comes from the parameters).
  io::UsdOptions usd;
  /// EXR preview pattern (empty: none), its camera (empty: framed on the first frame) and size.
  std::string render;
  std::optional<viewer::PreviewCamera> camera;
  int render_width = 960;
  int render_height = 540;
};

/// One output of a frame run: per-frame files from a pattern with a frame token (a .pvd
/// collection beside .vtp files), or, for a .usda name without a token, one layer holding every
/// frame as time samples, written when the run finishes.
class OutputSink {
 public:
  /// Throws std::invalid_argument when several frames go to a non-.usda name without a token.
  OutputSink(std::string pattern, std::size_t frames_num, const io::UsdOptions& usd);
  ~OutputSink();
  void write(const io::Geometry& geometry, int frame, double time,
             std::vector<std::string>& r_warnings);
  /// Writes what spans the sequence (the .usda layer, the .pvd collection).
  void finish();
  /// Whether one file holds the whole run (a .usda layer without a frame token).
  bool holds_whole_run() const { return layer_.has_value(); }
  /// The file `frame` goes to.
  std::string frame_path(int frame) const;
  /// Counts `frame`'s existing file as written (for the .pvd collection) without writing it.
  void add_existing(int frame, double time);

 private:
  std::string pattern_;
  bool sequence_;
  io::UsdOptions usd_;
  std::optional<io::UsdSequenceWriter> layer_;
  std::vector<io::PvdEntry> collection_;
};

/// Runs the job. Throws io::IoError / InputError (with the file named) on bad input; frames
/// finished before an error stay written.
void run_deform(const DeformJob& job);

/// `hairdeform check`: a whole shot's inputs, validated before a farm starts.
struct CheckJob {
  /// Optional: the groom is read (and its points checked) only when given.
  std::string groom;
  std::string guides_rest;
  std::string guides_anim;
  std::vector<int> frames;
  std::string skin_rest;
  std::string skin_anim;
  std::string report;
};

/// Reads every frame of the shot as `deform` would and checks it: the files exist and read, the
/// animated guides (and skin) match the rest topology, `v` / `accel` are on every frame or on
/// none, every value is finite. Writes the JSON report (also on failure), then throws
/// io::IoError naming the first bad frame's file and element.
void run_check(const CheckJob& job);

/// `hairdeform assemble`: what spans a shot, made from the per-frame files a chunked run wrote.
struct AssembleJob {
  std::vector<int> frames;
  /// Per-frame pattern (`.usda` or `.vtp`) and what it becomes: one `.usda` layer holding every
  /// frame as time samples (as a single run writes it), or the `.pvd` collection of the `.vtp`s.
  std::string in;
  std::string out;
  io::UsdOptions usd;
  /// Per-chunk `deform --report` files, merged into `report_out` (one shot report).
  std::vector<std::string> reports;
  std::string report_out;
};

/// Throws io::IoError naming the missing or bad file (nothing is written then).
void run_assemble(const AssembleJob& job);

/// `hairdeform capture`: writes the groom with `guides`, `weights`, `capture_iteration`.
void run_capture(const std::string& groom, const std::string& guides_rest, const std::string& out,
                 const Params& params, const std::string& report);

/// The cached capture's file in `dir` for these inputs: `capture-<SHA-256>.bgeo.sc`, the hash
/// over the program version, the effective parameters and the bytes of both files, so that any
/// change to them names another file.
std::filesystem::path capture_cache_path(const std::filesystem::path& dir, const std::string& groom,
                                         const std::string& guides_rest, const Params& params);

/// `hairdeform prepare`: writes the groom with `skinprim` / `skinprimuv`.
void run_prepare(const std::string& groom, const std::string& skin, const std::string& out);

}  // namespace hair::app
