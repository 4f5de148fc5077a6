// hairdeform-view: the interactive viewer for debugging guide selection. It runs the core in
// process (capture once, deform per frame) and shows the result through hair::viewer: the
// deformed groom, skin, guides, and for selected curves their captured guides at rest (blue)
// and deformed (red) with weights, or their blended, extended guide. Offscreen with
// --screenshot for scripts and tests.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/frames.h"
#include "hair/io/params_io.h"
#include "hair/node.h"
#include "hair/viewer/viewer.h"

namespace {

namespace fs = std::filesystem;
using namespace hair;
using Clock = std::chrono::steady_clock;

const char* kHelp =
    "hairdeform-view keys\n"
    "  Left / Right    previous / next frame      space      play / pause\n"
    "  Home / End      first / last frame         f          frame everything\n"
    "  slider (bottom right)  drag to any frame\n"
    "  click           select the curve under the mouse (adds to the selection)\n"
    "  0-9, Return     type a curve id, Return selects it; BackSpace edits\n"
    "  x               clear the selection        e          guide selection / extrapolated "
    "guides\n"
    "  m               next displacement mode     c          colour: uniform / guides / capture "
    "pass\n"
    "  + / -           max guides                 r / R      radius scale up / down\n"
    "  a / A           max angle up / down        l / L      min length ratio up / down\n"
    "  i / I           iterations up / down       g / s      toggle guides / skin\n"
    "  h               this help                  q, Escape  quit";

enum class ColorBy { Uniform, Guides, Iteration, Attribute };

struct Inputs {
  std::string groom, guides_rest, guides_anim, skin_rest, skin_anim, params_file;
  std::vector<std::string> set;
  std::string frames;
};

class Session {
 public:
  explicit Session(const Inputs& in) : in_(in) {
    groom_ = io::read_curves(in.groom);
    guides_rest_ = io::read_curves(in.guides_rest);
    if (!in.skin_rest.empty()) skin_rest_ = io::read_mesh(in.skin_rest);
    params_ = io::load_params(in.params_file, in.set);
    if (params_.debug != DebugMode::None) debug_mode_ = params_.debug;
    params_.debug = DebugMode::None;  // the viewer builds the debug geometry itself
    ws_.skip_velocity = true;         // nothing here draws motion vectors
    frames_ = in.frames.empty() ? detect_frames() : io::parse_frame_range(in.frames);
    if (frames_.empty()) throw io::IoError(in.guides_anim, "no animated guide frames found");
    recapture();
  }

  void recapture() {
    const auto start = Clock::now();
    setup_ = setup_node(groom_, guides_rest_, skin_rest_ ? &*skin_rest_ : nullptr, params_);
    capture_s_ = std::chrono::duration<double>(Clock::now() - start).count();
    uncaptured_flags_.assign(setup_.output_curves.size(), 0);
    for (std::size_t i = 0; i < setup_.output_curves.size(); ++i) {
      uncaptured_flags_[i] = setup_.capture.is_captured(setup_.output_curves[i]) ? 0 : 1;
    }
    cooked_ = -1;
  }

  void cook() {
    const int frame = frames_[frame_index_];
    if (cooked_ == frame) return;
    const CurveSet& anim = guides_at(frame);
    std::vector<Vec3f> skin;
    if (skin_rest_) skin = skin_at(frame);
    const auto start = Clock::now();
    cook_frame(setup_, groom_, guides_rest_, anim, skin_rest_ ? &*skin_rest_ : nullptr, skin, ws_,
               result_);
    deform_s_ = std::chrono::duration<double>(Clock::now() - start).count();
    skin_now_ = std::move(skin);
    cooked_ = frame;
  }

  void draw(viewer::Viewer& v) {
    cook();
    std::vector<float> values;
    if (color_by_ == ColorBy::Attribute) {
      values = attribute_values_;
    } else if (color_by_ != ColorBy::Uniform) {
      for (const int c : setup_.output_curves) {
        values.push_back(color_by_ == ColorBy::Guides ? float(setup_.capture.guides_of(c).size())
                                                      : float(setup_.capture.iteration[c]));
      }
    }
    v.update_groom(result_.deformed, values, uncaptured_flags_);
    v.update_guides(guides_at(frames_[frame_index_]));
    if (skin_rest_) v.update_skin(*skin_rest_, skin_now_);
    v.update_selection(build_debug_geometry(setup_, debug_mode_, selected_, groom_, guides_rest_,
                                            guides_at(frames_[frame_index_]), ws_.state,
                                            deformed_groom_points(setup_, ws_, result_)));
    v.update_status(status());
  }

  std::string status() const {
    char line[512];
    const char* modes[] = {"translate", "swing_pinned", "swing_slide"};
    std::snprintf(
        line, sizeof(line),
        "frame %d (%d/%zu)  |  %d curves, %d uncaptured  |  capture %.2f s, deform %.3f s\n"
        "%s  max_guides %d  radius_scale %.2f  max_angle %.2f  min_length %.2f  iterations %d",
        frames_[frame_index_], frame_index_ + 1, frames_.size(), groom_.curves_num(),
        static_cast<int>(setup_.uncaptured_curves.size()), capture_s_, deform_s_,
        modes[static_cast<int>(params_.mode)], params_.max_guides, params_.radius_scale,
        params_.max_angle, params_.min_length_ratio, params_.iterations);
    std::string text = line;
    text += "\n";
    text +=
        debug_mode_ == DebugMode::ExtrapolatedGuides ? "extrapolated guides" : "guide selection";
    text += " of:";
    if (selected_.empty()) text += " (click a curve or type its id)";
    for (const int c : selected_) text += " " + std::to_string(setup_.curve_ids[c]);
    if (!typed_.empty()) text += "   id: " + typed_ + "_";
    if (!message_.empty()) text += "   " + message_;
    text += "   (h: help)";
    return text;
  }

  /// Selects the curve with prim id `id`; throws std::invalid_argument for an unknown id.
  void select_id(std::int64_t id) {
    for (int c = 0; c < groom_.curves_num(); ++c) {
      if (setup_.curve_ids[c] == id) {
        if (std::find(selected_.begin(), selected_.end(), c) == selected_.end())
          selected_.push_back(c);
        return;
      }
    }
    throw std::invalid_argument("no curve has id " + std::to_string(id) +
                                " (ids are the groom's prim 'id', else curve numbers 0.." +
                                std::to_string(groom_.curves_num() - 1) + ")");
  }

  void key(const std::string& k, viewer::Viewer& v) {
    message_.clear();
    bool recap = false;
    if (k.size() == 1 && k[0] >= '0' && k[0] <= '9') {
      typed_ += k;
    } else if (k == "BackSpace") {
      if (!typed_.empty()) typed_.pop_back();
    } else if (k == "Return" || k == "KP_Enter") {
      if (!typed_.empty()) {
        try {
          select_id(std::stoll(typed_));
        } catch (const std::exception& e) {
          message_ = e.what();
        }
        typed_.clear();
      }
    } else if (k == "Escape" && !typed_.empty()) {
      typed_.clear();
    } else if (k == "q" || k == "Escape") {
      v.quit();
    } else if (k == "Right") {
      frame_index_ = (frame_index_ + 1) % static_cast<int>(frames_.size());
    } else if (k == "Left") {
      frame_index_ =
          (frame_index_ + static_cast<int>(frames_.size()) - 1) % static_cast<int>(frames_.size());
    } else if (k == "Home") {
      frame_index_ = 0;
    } else if (k == "End") {
      frame_index_ = static_cast<int>(frames_.size()) - 1;
    } else if (k == "space") {
      playing_ = !playing_;
    } else if (k == "f") {
      v.reset_camera();
    } else if (k == "x") {
      selected_.clear();
    } else if (k == "e") {
      debug_mode_ = debug_mode_ == DebugMode::GuideSelection ? DebugMode::ExtrapolatedGuides
                                                             : DebugMode::GuideSelection;
    } else if (k == "c") {
      color_by_ = static_cast<ColorBy>((static_cast<int>(color_by_) + 1) % 3);
    } else if (k == "g") {
      v.set_visible(viewer::Layer::Guides, !v.visible(viewer::Layer::Guides));
    } else if (k == "s") {
      v.set_visible(viewer::Layer::Skin, !v.visible(viewer::Layer::Skin));
    } else if (k == "h") {
      help_ = !help_;
      v.set_help(kHelp, help_);
    } else if (k == "m") {
      params_.mode = static_cast<DeformMode>((static_cast<int>(params_.mode) + 1) % 3);
      recap = true;
    } else if (k == "plus" || k == "equal" || k == "KP_Add") {
      params_.max_guides = std::min(params_.max_guides + 1, 32);
      recap = true;
    } else if (k == "minus" || k == "KP_Subtract") {
      params_.max_guides = std::max(params_.max_guides - 1, 1);
      recap = true;
    } else if (k == "r" || k == "R") {
      params_.radius_scale *= k == "r" ? 1.1 : 1.0 / 1.1;
      params_.radius_scale_relaxed = std::max(params_.radius_scale_relaxed, params_.radius_scale);
      recap = true;
    } else if (k == "a" || k == "A") {
      params_.max_angle = std::clamp(params_.max_angle + (k == "a" ? 0.05 : -0.05), 0.0, 3.14159);
      params_.max_angle_relaxed = std::max(params_.max_angle_relaxed, params_.max_angle);
      recap = true;
    } else if (k == "l" || k == "L") {
      params_.min_length_ratio =
          std::max(0.0, params_.min_length_ratio + (k == "l" ? 0.05 : -0.05));
      recap = true;
    } else if (k == "i" || k == "I") {
      params_.iterations = std::clamp(params_.iterations + (k == "i" ? 1 : -1), 1, 10);
      recap = true;
    } else {
      return;
    }
    if (recap) {
      std::vector<std::int64_t> ids;
      for (const int c : selected_) ids.push_back(setup_.curve_ids[c]);
      recapture();
    }
    draw(v);
  }

  void pick(int output_curve, viewer::Viewer& v) {
    if (output_curve < 0 || output_curve >= static_cast<int>(setup_.output_curves.size())) return;
    const int c = setup_.output_curves[output_curve];
    if (std::find(selected_.begin(), selected_.end(), c) == selected_.end()) selected_.push_back(c);
    message_ = "picked id " + std::to_string(setup_.curve_ids[c]);
    draw(v);
  }

  void tick(viewer::Viewer& v) {
    if (!playing_) return;
    frame_index_ = (frame_index_ + 1) % static_cast<int>(frames_.size());
    draw(v);
  }

  void set_frame(int frame) {
    const auto it = std::find(frames_.begin(), frames_.end(), frame);
    if (it == frames_.end()) {
      throw std::invalid_argument("frame " + std::to_string(frame) + " is not among the frames (" +
                                  std::to_string(frames_.front()) + "-" +
                                  std::to_string(frames_.back()) + ")");
    }
    frame_index_ = static_cast<int>(it - frames_.begin());
  }
  void set_debug_mode(DebugMode m) { debug_mode_ = m; }
  /// The selected curves' ids, for scripted runs.
  std::vector<std::int64_t> selected_ids() const {
    std::vector<std::int64_t> ids;
    for (const int c : selected_) ids.push_back(setup_.curve_ids[c]);
    return ids;
  }
  const Params& params() const { return params_; }
  void set_color_by(ColorBy c) { color_by_ = c; }
  /// Colours curves by a numeric groom attribute: a prim attribute's first component, or a
  /// point attribute's mean over the curve. Throws std::invalid_argument naming what exists.
  void color_by_attribute(const std::string& name) {
    const Attribute* prim = groom_.curve_attributes().find(name);
    const Attribute* point = groom_.point_attributes().find(name);
    const Attribute* a = prim != nullptr ? prim : point;
    if (a == nullptr || !a->is_numeric() || a->is_array()) {
      std::string names;
      for (const AttributeSet* set : {&groom_.curve_attributes(), &groom_.point_attributes()}) {
        for (const Attribute& x : set->all()) {
          if (x.is_numeric() && !x.is_array()) names += (names.empty() ? "" : ", ") + x.name();
        }
      }
      throw std::invalid_argument("--color-by: the groom has no numeric attribute '" + name +
                                  "' (it has: " + names + ")");
    }
    const auto value = [&](std::int64_t i) -> float {
      const std::int64_t at = i * a->tuple_size();
      switch (a->type()) {
        case AttrType::Float32:
          return a->values<float>()[at];
        case AttrType::Float64:
          return float(a->values<double>()[at]);
        case AttrType::Int32:
          return float(a->values<std::int32_t>()[at]);
        case AttrType::Int64:
          return float(a->values<std::int64_t>()[at]);
        case AttrType::String:
          return 0.0f;
      }
      return 0.0f;
    };
    attribute_values_.clear();
    for (const int c : setup_.output_curves) {
      if (a == prim) {
        attribute_values_.push_back(value(c));
      } else {
        float sum = 0.0f;
        for (const int p : groom_.points(c)) sum += value(p);
        attribute_values_.push_back(groom_.points(c).size > 0 ? sum / float(groom_.points(c).size)
                                                              : 0.0f);
      }
    }
    color_by_ = ColorBy::Attribute;
  }
  int frame_value() const { return frames_[frame_index_]; }
  int first_frame() const { return frames_.front(); }
  int last_frame() const { return frames_.back(); }
  void jump_to(int frame, viewer::Viewer& v) {
    const auto it = std::lower_bound(frames_.begin(), frames_.end(), frame);
    frame_index_ =
        std::clamp(static_cast<int>(it - frames_.begin()), 0, static_cast<int>(frames_.size()) - 1);
    draw(v);
  }

 private:
  std::vector<int> detect_frames() const {
    std::vector<int> frames;
    if (!io::has_frame_token(in_.guides_anim)) return {1};
    for (int f = 0; f < 100000; ++f) {
      if (fs::exists(io::expand_frame_path(in_.guides_anim, f))) {
        frames.push_back(f);
      } else if (!frames.empty()) {
        break;
      }
      if (f > 10 && frames.empty()) break;
    }
    return frames;
  }

  const CurveSet& guides_at(int frame) {
    auto it = guide_cache_.find(frame);
    if (it == guide_cache_.end()) {
      const std::string path = io::has_frame_token(in_.guides_anim)
                                   ? io::expand_frame_path(in_.guides_anim, frame)
                                   : in_.guides_anim;
      it = guide_cache_.emplace(frame, io::read_curves(path)).first;
    }
    return it->second;
  }

  std::vector<Vec3f> skin_at(int frame) {
    if (io::is_point_cache(in_.skin_anim)) {
      if (!skin_cache_) skin_cache_ = io::read_pc2(in_.skin_anim);
      const int sample =
          std::clamp(static_cast<int>(std::lround((float(frame) - skin_cache_->start_frame) /
                                                  skin_cache_->sample_rate)),
                     0, skin_cache_->samples_num - 1);
      const auto s = skin_cache_->sample(sample);
      return {s.begin(), s.end()};
    }
    const Mesh m = io::read_mesh(io::expand_frame_path(in_.skin_anim, frame));
    return {m.positions().begin(), m.positions().end()};
  }

  Inputs in_;
  CurveSet groom_;
  CurveSet guides_rest_;
  std::optional<Mesh> skin_rest_;
  std::optional<io::PointCache> skin_cache_;
  std::vector<Vec3f> skin_now_;
  Params params_;
  NodeSetup setup_;
  FrameWorkspace ws_;
  FrameResult result_;
  std::vector<int> frames_;
  int frame_index_ = 0;
  int cooked_ = -1;
  std::map<int, CurveSet> guide_cache_;
  std::vector<int> selected_;
  std::vector<std::uint8_t> uncaptured_flags_;
  DebugMode debug_mode_ = DebugMode::GuideSelection;
  ColorBy color_by_ = ColorBy::Uniform;
  std::vector<float> attribute_values_;
  std::string typed_;
  std::string message_;
  bool playing_ = false;
  bool help_ = false;
  double capture_s_ = 0.0;
  double deform_s_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hairdeform-view: look at a deformed groom and debug which guides drive which curves"};
  Inputs in;
  std::string demo_dir;
  int frame = 0;
  std::string select;
  std::string screenshot;
  std::string size = "1280x800";
  std::string debug = "guide_selection";
  std::string color = "uniform";
  bool boxes = false;
  std::vector<std::string> keys;
  std::vector<std::string> picks;
  int orbit = 0;
  app.add_option("DEMO_DIR", demo_dir,
                 "A folder written by `hairdeform demo` (instead of the inputs below)");
  app.add_option("--groom", in.groom, "Dense groom at rest");
  app.add_option("--guides-rest", in.guides_rest, "Guides at rest");
  app.add_option("--guides-anim", in.guides_anim, "Animated guides with a frame token");
  app.add_option("--frames", in.frames, "Frames A-B (default: every frame found)");
  app.add_option("--skin-rest", in.skin_rest, "Skin at rest");
  app.add_option("--skin-anim", in.skin_anim, "Animated skin (pattern or .pc2)");
  app.add_option("--params", in.params_file, "JSON parameter file");
  app.add_option("--set", in.set, "Override a parameter: key=value")->take_all();
  app.add_option("--frame", frame, "Frame to show first");
  app.add_option("--select", select, "Curve ids to select, comma separated");
  app.add_option("--debug", debug, "guide_selection or extrapolated_guides")
      ->check(CLI::IsMember({"guide_selection", "extrapolated_guides"}));
  app.add_option("--color-by", color,
                 "uniform, guides (count), iteration (capture pass) or a groom attribute name");
  app.add_option("--screenshot", screenshot, "Render offscreen to this PNG and exit");
  app.add_option("--size", size, "Window or image size WxH");
  app.add_flag("--boxes", boxes, "With --screenshot: print the selection's pixel boxes as JSON");
  app.add_option("--keys", keys, "With --screenshot: key presses to replay first (VTK key names)")
      ->delimiter(',');
  app.add_option("--orbit", orbit,
                 "With --screenshot: first render N camera steps of 3 degrees and print the mean "
                 "time per frame");
  app.add_option("--pick", picks, "With --screenshot: clicks to replay first, as X:Y pixels")
      ->delimiter(',');
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // usage errors exit 2, like bad parameters
  }

  try {
    if (!demo_dir.empty()) {
      const fs::path d = fs::path(demo_dir) / "inputs";
      if (!fs::exists(d / "groom.bgeo.sc"))
        throw hair::io::IoError(demo_dir, "not a demo folder (no inputs/groom.bgeo.sc)");
      in.groom = (d / "groom.bgeo.sc").string();
      in.guides_rest = (d / "guides_rest.bgeo.sc").string();
      in.guides_anim = (d / "guides_anim.$F4.bgeo.sc").string();
      if (fs::exists(d / "skin_rest.obj")) {
        in.skin_rest = (d / "skin_rest.obj").string();
        in.skin_anim = (d / "skin_anim.$F4.bgeo.sc").string();
      }
    }
    if (in.groom.empty() || in.guides_rest.empty() || in.guides_anim.empty()) {
      throw std::invalid_argument(
          "give a demo folder, or --groom, --guides-rest and --guides-anim");
    }
    int width = 1280, height = 800;
    if (std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2 || width < 16 || height < 16) {
      throw std::invalid_argument("--size must be WxH, e.g. 1280x800");
    }
    Session session(in);
    if (frame != 0) session.set_frame(frame);
    session.set_debug_mode(debug == "extrapolated_guides" ? hair::DebugMode::ExtrapolatedGuides
                                                          : hair::DebugMode::GuideSelection);
    if (color == "guides" || color == "iteration" || color == "uniform") {
      session.set_color_by(color == "guides"      ? ColorBy::Guides
                           : color == "iteration" ? ColorBy::Iteration
                                                  : ColorBy::Uniform);
    } else {
      session.color_by_attribute(color);
    }
    if (!select.empty()) {
      std::string rest = select;
      while (!rest.empty()) {
        const std::size_t comma = rest.find(',');
        const std::string item = rest.substr(0, comma);
        std::size_t used = 0;
        long long id = 0;
        try {
          id = std::stoll(item, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != item.size() || item.empty())
          throw std::invalid_argument("--select: '" + item + "' is not a curve id");
        session.select_id(id);
        if (comma == std::string::npos) break;
        rest = rest.substr(comma + 1);
      }
    }
    hair::viewer::ViewerOptions options;
    options.width = width;
    options.height = height;
    options.offscreen = !screenshot.empty();
    hair::viewer::Viewer view(options);
    session.draw(view);
    if (!screenshot.empty()) {
      // Scripted interaction, exactly as the keys and clicks of the interactive loop.
      view.render();
      for (const std::string& p : picks) {
        int x = 0, y = 0;
        if (std::sscanf(p.c_str(), "%d:%d", &x, &y) != 2)
          throw std::invalid_argument("--pick takes X:Y, got '" + p + "'");
        session.pick(view.pick_curve(x, y), view);
        view.render();
      }
      for (const std::string& k : keys) session.key(k, view);
      if (orbit > 0) {
        for (const bool thinned : {true, false}) {
          view.set_interacting(thinned);
          const auto start = Clock::now();
          for (int i = 0; i < orbit; ++i) {
            view.orbit(3.0);
            view.render();
          }
          const double ms =
              std::chrono::duration<double, std::milli>(Clock::now() - start).count() / orbit;
          std::fprintf(
              stderr,
              "camera motion (%s groom): %.1f ms per frame (%.1f frames/s) over %d frames\n",
              thinned ? "thinned" : "full", ms, 1000.0 / ms, orbit);
        }
        view.set_interacting(false);
      }
      view.save_png(screenshot);
      if (boxes) {
        std::printf("{");
        const char* roles[] = {"curve", "guide_rest", "guide_anim", "blended_rest", "blended_anim"};
        for (int i = 0; i < 5; ++i) {
          const hair::viewer::ScreenBox b = view.selection_box(roles[i]);
          std::printf("%s\"%s\": %s", i ? ", " : "", roles[i], b.empty() ? "null" : "");
          if (!b.empty()) std::printf("[%d, %d, %d, %d]", b.x0, b.y0, b.x1, b.y1);
        }
        const hair::Params& p = session.params();
        std::printf(", \"selected\": [");
        const auto ids = session.selected_ids();
        for (std::size_t i = 0; i < ids.size(); ++i)
          std::printf("%s%lld", i ? ", " : "", static_cast<long long>(ids[i]));
        std::printf("], \"max_guides\": %d, \"mode\": %d, \"iterations\": %d}\n", p.max_guides,
                    static_cast<int>(p.mode), p.iterations);
      }
      std::fprintf(stderr, "wrote %s\n", screenshot.c_str());
      return 0;
    }
    view.set_frame_slider(session.first_frame(), session.last_frame(), session.frame_value(),
                          [&](int f) { session.jump_to(f, view); });
    view.run(
        [&](const std::string& k) {
          session.key(k, view);
          view.set_frame_slider_value(session.frame_value());
        },
        [&](int c) { session.pick(c, view); },
        [&] {
          session.tick(view);
          view.set_frame_slider_value(session.frame_value());
        });
  } catch (const hair::io::IoError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const hair::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
