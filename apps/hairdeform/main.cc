// hairdeform: command-line front end. Parses options, calls io/core, reports errors as one
// line on stderr naming the file and element, and exits non-zero on any error.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <system_error>

#include "demo.h"
#include "hair/check.h"
#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/frames.h"
#include "hair/io/houdini.h"
#include "hair/io/params_io.h"
#include "hair/io/usd.h"
#include "hair/params.h"
#include "hair/viewer/preview.h"
#include "info.h"
#include "pipeline.h"
#include "real_scenes.h"

#include <tbb/global_control.h>
#include <unistd.h>

namespace {

void print_warnings(const hair::io::Warnings& warnings) {
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

int run_info(const std::string& file, bool as_json) {
  hair::io::Warnings warnings;
  const std::string text = hair::app::describe_file(file, as_json, warnings);
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (!as_json) print_warnings(warnings);
  return 0;
}

int run_convert(const std::string& in, const std::string& out, const std::string& frames_text,
                hair::io::UsdOptions usd) {
  const double fps = usd.fps;
  if (!hair::io::can_write_geometry(out)) {
    throw hair::io::IoError(
        out, "cannot write this format (writable: " + hair::io::writable_suffixes() + ")");
  }
  std::vector<int> frames;
  if (!frames_text.empty()) {
    frames = hair::io::parse_frame_range(frames_text);
    const bool one_layer =
        hair::io::format_suffix(out) == ".usda" && !hair::io::has_frame_token(out);
    const bool in_layer = hair::io::format_suffix(in) == ".usda" && !hair::io::has_frame_token(in);
    if ((!hair::io::has_frame_token(in) && !in_layer) ||
        (!hair::io::has_frame_token(out) && !one_layer)) {
      throw std::invalid_argument(
          "--frames needs a frame token ($F, $F4 or ####) in IN and OUT (or OUT a .usda layer)");
    }
  } else if (hair::io::has_frame_token(out)) {
    throw std::invalid_argument("OUT has a frame token; give --frames");
  }
  const bool sequence = !frames.empty();
  if (!sequence) frames.push_back(0);
  std::vector<hair::io::PvdEntry> collection;
  std::optional<hair::io::UsdSequenceWriter> layer;
  if (sequence && !hair::io::has_frame_token(out)) layer.emplace(out, usd);
  std::optional<hair::io::UsdLayer> in_layer;
  if (sequence && !hair::io::has_frame_token(in)) in_layer.emplace(in);
  for (const int frame : frames) {
    const std::string in_path = sequence ? hair::io::expand_frame_path(in, frame) : in;
    const std::string out_path = sequence ? hair::io::expand_frame_path(out, frame) : out;
    hair::io::Warnings warnings;
    const hair::io::Geometry geometry = in_layer ? in_layer->geometry(frame, &warnings)
                                                 : hair::io::read_geometry(in_path, &warnings);
    const double time = sequence ? frame / fps : 0.0;
    if (layer) {
      layer->add_frame(geometry, frame, &warnings);
      print_warnings(warnings);
      continue;
    }
    if (hair::io::format_suffix(out_path) == ".usda") {
      if (sequence) {
        hair::io::UsdSequenceWriter one(out_path, usd);
        one.add_frame(geometry, frame, &warnings);
        one.finish();
      } else {
        hair::io::write_usda(out_path, geometry, usd, &warnings);
      }
    } else if (hair::io::format_suffix(out_path) == ".vtp") {
      hair::io::write_vtp(out_path, geometry, time, &warnings);
      collection.push_back({time, std::filesystem::path(out_path).filename().string()});
    } else {
      hair::io::write_geometry(out_path, geometry, &warnings);
    }
    print_warnings(warnings);
    std::fprintf(stderr, "wrote %s (%lld points, %d primitives)\n", out_path.c_str(),
                 static_cast<long long>(geometry.points_num()), geometry.prims_num());
  }
  if (layer) {
    layer->finish();
    std::fprintf(stderr, "wrote %s (%zu frames as time samples)\n", out.c_str(), frames.size());
  }
  if (sequence && hair::io::format_suffix(out) == ".vtp") {
    const std::filesystem::path pvd = hair::io::collection_path_for(out);
    hair::io::write_pvd(pvd, collection);
    std::fprintf(stderr, "wrote %s (%zu frames)\n", pvd.c_str(), collection.size());
  }
  return 0;
}

hair::viewer::PreviewCamera parse_camera(const std::string& text) {
  std::vector<float> v;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t end = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, end - at);
    char* stop = nullptr;
    const float x = std::strtof(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(x)) {
      throw std::invalid_argument("--camera: '" + item +
                                  "' is not a number (expected EX,EY,EZ,TX,TY,TZ[,FOV])");
    }
    v.push_back(x);
    at = end + 1;
  }
  if (v.size() != 6 && v.size() != 7)
    throw std::invalid_argument("--camera needs 6 or 7 numbers: EX,EY,EZ,TX,TY,TZ[,FOV]");
  hair::viewer::PreviewCamera c;
  c.eye = hair::Vec3f(v[0], v[1], v[2]);
  c.target = hair::Vec3f(v[3], v[4], v[5]);
  if (v.size() == 7) c.fov = v[6];
  if ((c.eye - c.target).norm() == 0.0f || !(c.fov > 0.0f && c.fov < 180.0f)) {
    throw std::invalid_argument(
        "--camera: the eye must differ from the target and the field of view lie in (0, 180)");
  }
  return c;
}

void parse_size(const std::string& text, int& r_width, int& r_height) {
  char x = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &r_width, &x, &r_height, &rest) != 3 || x != 'x' ||
      r_width <= 0 || r_height <= 0) {
    throw std::invalid_argument("--size '" + text + "': expected WxH, e.g. 960x540");
  }
}

int run_params(const std::string& params_file, const std::vector<std::string>& overrides) {
  const hair::Params params = hair::io::load_params(params_file, overrides);
  const std::string json = hair::io::params_to_json(params);
  std::fwrite(json.data(), 1, json.size(), stdout);
  for (const std::string& w : hair::param_warnings(params)) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  hair::io::remove_temporaries_on_termination();
  CLI::App app{"hairdeform " HAIR_VERSION
               ": deforms a dense hair groom from animated guide curves"};
  app.require_subcommand(1);
  // Options of the program (--threads) are also accepted after the subcommand, as SPEC §11
  // writes them: `hairdeform deform ... --threads 1`.
  app.fallthrough();
  app.set_version_flag("--version", "hairdeform " HAIR_VERSION);

  std::string info_file;
  bool info_json = false;
  CLI::App* info =
      app.add_subcommand("info", "Describe a geometry file: counts, bounds, attributes");
  info->add_option("FILE", info_file,
                   "File to describe (" + hair::io::readable_suffixes() + " .pc2)")
      ->required();
  info->add_flag("--json", info_json, "Print JSON instead of text");

  std::string convert_in;
  std::string convert_out;
  CLI::App* convert = app.add_subcommand("convert", "Convert geometry between file formats");
  convert->add_option("IN", convert_in, "Input (" + hair::io::readable_suffixes() + ")")
      ->required();
  convert->add_option("OUT", convert_out, "Output (" + hair::io::writable_suffixes() + ")")
      ->required();
  std::string convert_frames;
  hair::io::UsdOptions convert_usd;
  convert->add_option(
      "--frames", convert_frames,
      "Convert a sequence: A-B or A-BxS, with $F/$F4/#### in IN and OUT (a .vtp "
      "sequence also gets a .pvd collection; a .usda without a token holds all frames)");
  convert
      ->add_option("--fps", convert_usd.fps,
                   "Frames per second (.pvd time values, USD timeCodesPerSecond)")
      ->check(CLI::PositiveNumber)
      ->default_val(24.0);
  // Stage settings of written .usda layers.
  const auto add_usd_options = [](CLI::App* cmd, hair::io::UsdOptions& o) {
    cmd->add_option("--up-axis", o.up_axis, "USD upAxis of .usda outputs")
        ->check(CLI::IsMember({"Y", "Z"}))
        ->default_val("Y");
    cmd->add_option("--meters-per-unit", o.meters_per_unit, "USD metersPerUnit of .usda outputs")
        ->check(CLI::PositiveNumber)
        ->default_val(1.0);
    cmd->add_option("--width", o.width,
                    "Curve width for .usda outputs when the curves have no width/pscale (default "
                    "0.1 mm in scene units)")
        ->check(CLI::PositiveNumber);
  };
  add_usd_options(convert, convert_usd);

  std::string params_file;
  std::vector<std::string> params_set;
  CLI::App* params = app.add_subcommand(
      "params", "Print every deformer parameter with its value (defaults unless changed) as JSON");
  params->add_option("--params", params_file, "JSON parameter file to apply first");
  params->add_option("--set", params_set, "Override one parameter: key=value")->take_all();

  // Deformer parameters shared by capture and deform.
  struct ParamOptions {
    std::string file;
    std::vector<std::string> set;
  };
  const auto add_param_options = [](CLI::App* cmd, ParamOptions& o) {
    cmd->add_option("--params", o.file, "JSON parameter file (hairdeform params prints all keys)");
    cmd->add_option("--set", o.set, "Override one parameter: key=value (repeatable)")->take_all();
  };
  const auto make_params = [](const ParamOptions& o) {
    return hair::io::load_params(o.file, o.set);
  };
  bool drop_unknown = false;
  app.add_flag(
      "--drop-unknown-attributes", drop_unknown,
      "Drop attributes of types hairdeform does not read (and Houdini indexpair attributes "
      "on curves), with a warning naming each, instead of failing");
  int threads = 0;
  app.add_option("--threads", threads,
                 "Threads for everything that computes, reads and writes (default: all cores; 1 = "
                 "one thread)")
      ->check(CLI::NonNegativeNumber);

  hair::app::DeformJob job;
  ParamOptions deform_params;
  std::string frames_text;
  CLI::App* deform =
      app.add_subcommand("deform", "Capture once, then deform the groom for every frame");
  deform->add_option("--groom", job.groom, "Dense groom at rest")->required();
  deform->add_option("--guides-rest", job.guides_rest, "Guide curves at rest")->required();
  deform
      ->add_option("--guides-anim", job.guides_anim,
                   "Animated guides, with a frame token: 'A.$F4.bgeo.sc'")
      ->required();
  deform->add_option("--frames", frames_text, "Frames: A-B, A-BxS or one frame")->required();
  deform->add_option("--out", job.out, "Deformed groom pattern (repeat for several formats)")
      ->required();
  deform->add_option("--uncaptured", job.uncaptured_out, "Uncaptured curves (at rest) pattern");
  deform->add_option("--debug-out", job.debug_out, "Debug geometry pattern (with --set debug=...)");
  deform->add_option("--skin-rest", job.skin_rest,
                     "Skin mesh at rest (root attachment, uncaptured=skin)");
  deform->add_option("--skin-anim", job.skin_anim,
                     "Animated skin: per-frame pattern or a .pc2 cache");
  std::string deform_report;
  deform->add_option("--report", job.report, "Write a JSON run report");
  std::string shot_text;
  deform->add_option("--shot-frames", shot_text,
                     "The shot's frames A-B (velocity_source=frames: differences are one-sided "
                     "only at its ends, so chunks of a shot write the bytes of one run)");
  deform->add_flag("--skip-existing", job.skip_existing,
                   "Skip the frames whose every output file exists (a retried farm chunk redoes "
                   "only the missing ones; outputs are written atomically)");
  add_param_options(deform, deform_params);
  add_usd_options(deform, job.usd);
  std::string camera_text;
  std::string size_text = "960x540";
  deform->add_option(
      "--render", job.render,
      "Render each frame offscreen into a multi-channel EXR: RGBA, Z, forward.u/v, backward.u/v "
      "(pattern with a frame token; needs an X display, e.g. xvfb-run)");
  deform->add_option(
      "--camera", camera_text,
      "Preview camera EX,EY,EZ,TX,TY,TZ[,FOV] (eye, target, vertical field of view in degrees; "
      "default: framed on the first frame, looking along -Z)");
  deform->add_option("--size", size_text, "Preview size WxH")->default_val("960x540");

  hair::app::CheckJob check_job;
  std::string check_frames;
  CLI::App* check = app.add_subcommand(
      "check",
      "Validate a whole shot's inputs before a farm starts (every frame, read as deform does)");
  check->add_option("--groom", check_job.groom,
                    "Dense groom at rest (optional: also read and checked)");
  check->add_option("--guides-rest", check_job.guides_rest, "Guide curves at rest")->required();
  check
      ->add_option("--guides-anim", check_job.guides_anim,
                   "Animated guides: pattern with $F/$F4/#### or one .usda layer")
      ->required();
  check->add_option("--frames", check_frames, "Frames: A-B, A-BxS or one frame")->required();
  check->add_option("--skin-rest", check_job.skin_rest, "Skin mesh at rest");
  check->add_option("--skin-anim", check_job.skin_anim, "Animated skin: pattern, or a .pc2 cache");
  check->add_option("--report", check_job.report, "Write a JSON report (also when a frame fails)");

  hair::app::AssembleJob assemble_job;
  std::string assemble_frames;
  CLI::App* assemble = app.add_subcommand(
      "assemble",
      "After a chunked run: one .usda layer or .pvd from the per-frame files, one "
      "shot report from the chunks' reports");
  assemble->add_option("--frames", assemble_frames, "The shot's frames: A-B, A-BxS or one frame");
  assemble->add_option("--in", assemble_job.in, "Per-frame files: 'out/groom.$F4.usda' or '.vtp'");
  assemble->add_option("--out", assemble_job.out,
                       "One .usda layer (from .usda) or a .pvd (from .vtp)");
  assemble->add_option("--reports", assemble_job.reports, "Per-chunk deform --report files")
      ->take_all();
  assemble->add_option("--report", assemble_job.report_out, "The merged shot report");
  add_usd_options(assemble, assemble_job.usd);
  CLI::Option* assemble_fps =
      assemble->add_option("--fps", assemble_job.usd.fps, "Frames per second (the run's fps)")
          ->default_val(24.0)
          ->check(CLI::PositiveNumber);
  std::string assemble_params;
  assemble
      ->add_option("--params", assemble_params,
                   "The run's JSON parameter file: its fps (instead of --fps)")
      ->excludes(assemble_fps);

  std::string capture_groom, capture_guides, capture_out, capture_report;
  ParamOptions capture_params;
  CLI::App* capture =
      app.add_subcommand("capture", "Capture guides once and store guides/weights on the groom");
  capture->add_option("--groom", capture_groom, "Dense groom at rest")->required();
  capture->add_option("--guides-rest", capture_guides, "Guide curves at rest")->required();
  std::string capture_out_dir;
  CLI::Option* capture_out_option = capture->add_option(
      "--out", capture_out, "Groom with prim guides, weights, capture_iteration");
  capture
      ->add_option("--out-dir", capture_out_dir,
                   "Cache folder: writes DIR/capture-<SHA-256 of version, parameters and input "
                   "bytes>.bgeo.sc unless it exists, and prints its path")
      ->excludes(capture_out_option);
  capture->add_option("--report", capture_report, "Write a JSON report");
  add_param_options(capture, capture_params);

  std::string prepare_groom, prepare_skin, prepare_out;
  CLI::App* prepare =
      app.add_subcommand("prepare", "Bind curve roots to a skin mesh (skinprim, skinprimuv)");
  prepare->add_option("--groom", prepare_groom, "Dense groom at rest")->required();
  prepare->add_option("--skin", prepare_skin, "Skin mesh at rest")->required();
  prepare->add_option("--out", prepare_out, "Groom with prim skinprim, skinprimuv")->required();

  std::string demo_out = "out/demo";
  int demo_curves = 0;
  int demo_frames = 0;
  CLI::App* demo =
      app.add_subcommand("demo", "Build the built-in scene, deform it and write every output");
  demo->add_option("--out", demo_out, "Output folder")->default_val("out/demo");
  demo->add_option("--curves", demo_curves, "Dense curves (default 50000)")
      ->check(CLI::PositiveNumber);
  demo->add_option("--frames", demo_frames, "Frames (default 48)")->check(CLI::PositiveNumber);
  int demo_guides = 0;
  demo->add_option("--guides", demo_guides,
                   "Guides to choose from the groom (default: curves/160; bear 1200, ponytail 150)")
      ->check(CLI::PositiveNumber);
  bool demo_inputs_only = false;
  demo->add_flag("--inputs-only", demo_inputs_only,
                 "Write the default scene's inputs (DIR/inputs/) and stop, without deforming");
  std::string demo_scene = "default";
  std::string demo_data;
  demo->add_option(
          "--scene", demo_scene,
          "default (built-in, no input files), bear or ponytail (real TressFX grooms from data/)")
      ->check(CLI::IsMember({"default", "bear", "ponytail"}))
      ->default_val("default");
  demo->add_option(
      "--data", demo_data,
      "Data folder for --scene (default: $HAIRDEFORM_DATA, else data/ of the checkout)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2, like bad parameters.
    return app.exit(e) == 0 ? 0 : 2;
  }

  hair::io::set_drop_unknown_attributes(drop_unknown);
  // The limit holds until the process ends (never destroyed): lifting it at the end of main
  // would wake TBB's workers just to let them exit.
  if (threads > 0) new tbb::global_control(tbb::global_control::max_allowed_parallelism, threads);
  const bool progress = isatty(STDERR_FILENO) != 0;
  try {
    if (*deform) {
      job.params = make_params(deform_params);
      job.frames = hair::io::parse_frame_range(frames_text);
      if (!shot_text.empty()) {
        const std::vector<int> shot = hair::io::parse_frame_range(shot_text);
        job.shot = std::pair{shot.front(), shot.back()};
      }
      job.progress = progress;
      if (!camera_text.empty()) job.camera = parse_camera(camera_text);
      parse_size(size_text, job.render_width, job.render_height);
      hair::app::run_deform(job);
      return 0;
    }
    if (*assemble) {
      if (!assemble_job.in.empty()) {
        if (assemble_frames.empty()) throw std::invalid_argument("assemble: --in needs --frames");
        assemble_job.frames = hair::io::parse_frame_range(assemble_frames);
      }
      if (!assemble_params.empty())
        assemble_job.usd.fps = hair::io::load_params(assemble_params, {}).fps;
      if (assemble_job.in.empty() && assemble_job.reports.empty())
        throw std::invalid_argument("assemble: give --in/--out, --reports/--report or both");
      hair::app::run_assemble(assemble_job);
      return 0;
    }
    if (*check) {
      check_job.frames = hair::io::parse_frame_range(check_frames);
      hair::app::run_check(check_job);
      std::printf("check: %zu frames ok\n", check_job.frames.size());
      return 0;
    }
    if (*capture) {
      const hair::Params capture_with = make_params(capture_params);
      if (capture_out_dir.empty()) {
        if (capture_out.empty()) throw std::invalid_argument("capture needs --out or --out-dir");
        hair::app::run_capture(capture_groom, capture_guides, capture_out, capture_with,
                               capture_report);
        return 0;
      }
      const std::filesystem::path cached = hair::app::capture_cache_path(
          capture_out_dir, capture_groom, capture_guides, capture_with);
      if (std::filesystem::exists(cached)) {
        std::fprintf(stderr, "capture: cached %s\n", cached.c_str());
      } else {
        std::filesystem::create_directories(capture_out_dir);
        hair::app::run_capture(capture_groom, capture_guides, cached.string(), capture_with,
                               capture_report);
      }
      std::printf("%s\n", cached.c_str());
      return 0;
    }
    if (*prepare) {
      hair::app::run_prepare(prepare_groom, prepare_skin, prepare_out);
      return 0;
    }
    if (*demo) {
      if (demo_scene != "default") {
        if (demo_curves > 0 || demo_frames > 0 || demo_inputs_only)
          throw std::invalid_argument(
              "--curves, --frames and --inputs-only are for the default scene");
        const std::filesystem::path data = demo_data.empty() ? hair::app::default_data_dir(argv[0])
                                                             : std::filesystem::path(demo_data);
        hair::app::run_real_scene(demo_scene, data,
                                  demo_out == "out/demo" ? "out/" + demo_scene : demo_out,
                                  demo_guides, progress);
        return 0;
      }
      hair::app::run_demo(demo_out, demo_curves, demo_frames, demo_guides, demo_inputs_only,
                          progress);
      return 0;
    }
    if (*info) return run_info(info_file, info_json);
    if (*convert) return run_convert(convert_in, convert_out, convert_frames, convert_usd);
    if (*params) return run_params(params_file, params_set);
  } catch (const hair::io::IoError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const hair::ContractError& e) {
    std::fprintf(stderr, "internal error (please report): %s\n", e.what());
    return 3;
  } catch (const std::system_error& e) {
    // A thread that cannot start: its stack could not be mapped (ulimit -v, or memory).
    if (e.code() == std::errc::resource_unavailable_try_again ||
        e.code() == std::errc::not_enough_memory) {
      std::fprintf(stderr, "error: %s\n", hair::out_of_memory("starting a thread").c_str());
    } else {
      std::fprintf(stderr, "error: %s\n", hair::one_line(e.what()).c_str());
    }
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: %s\n", hair::out_of_memory("for these inputs").c_str());
    return 1;
  } catch (const std::exception& e) {
    // TBB reports a worker thread it could not start as a runtime_error with this text.
    if (std::string_view(e.what()).starts_with("pthread_create has failed")) {
      std::fprintf(stderr, "error: %s\n", hair::out_of_memory("starting a thread").c_str());
    } else {
      std::fprintf(stderr, "error: %s\n", hair::one_line(e.what()).c_str());
    }
    return 1;
  }
  return 0;
}
// Out of memory before the commands' own handlers (setting up the command line, TBB's limit).
catch (const std::bad_alloc&) {
  std::fprintf(stderr, "error: %s\n", hair::out_of_memory("starting").c_str());
  return 1;
}
