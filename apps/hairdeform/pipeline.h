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
#include "hair/mesh.h"
#include "hair/params.h"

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
};

/// Runs the job. Throws io::IoError / InputError (with the file named) on bad input; frames
/// finished before an error stay written.
void run_deform(const DeformJob& job);

/// `hairdeform capture`: writes the groom with `guides`, `weights`, `capture_iteration`.
void run_capture(const std::string& groom, const std::string& guides_rest, const std::string& out,
                 const Params& params, const std::string& report);

/// `hairdeform prepare`: writes the groom with `skinprim` / `skinprimuv`.
void run_prepare(const std::string& groom, const std::string& skin, const std::string& out);

}  // namespace hair::app
