/// \file
/// The VTK scene behind `hairdeform-view`: the deformed groom as thin lines, the skin, the
/// animated guides, and the guide-selection debug geometry of SPEC §8 (rest guides blue,
/// deformed guides red, weights as labels, extensions in lighter colours). The viewer only
/// consumes data through `update_*` calls; it reads no files and runs no algorithm, so it can be
/// driven and tested headless (offscreen rendering).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "hair/curves.h"
#include "hair/mesh.h"

namespace hair::viewer {

struct ViewerOptions {
  int width = 1280;
  int height = 800;
  /// Render without a window (screenshots, tests).
  bool offscreen = false;
};

/// A pixel rectangle in image coordinates (origin top-left); empty when nothing is visible.
struct ScreenBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

/// Toggleable layers.
enum class Layer { Groom, Uncaptured, Skin, Guides, Selection };

/// Colours used for the selection debug geometry (RGB, 0..1), fixed so tests can find them.
struct Palette {
  static constexpr float kRestGuide[3] = {0.15f, 0.35f, 1.0f};
  static constexpr float kAnimGuide[3] = {1.0f, 0.15f, 0.1f};
  static constexpr float kRestExtension[3] = {0.55f, 0.8f, 1.0f};
  static constexpr float kAnimExtension[3] = {1.0f, 0.7f, 0.2f};
  static constexpr float kSelectedCurve[3] = {1.0f, 1.0f, 1.0f};
};

class Viewer {
 public:
  explicit Viewer(const ViewerOptions& options);
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  /// The deformed groom; `curve_values` (one per curve, or empty for a uniform colour) is
  /// mapped to colour over [min, max]; curves flagged in `uncaptured` (one per curve, or empty)
  /// are drawn highlighted.
  void update_groom(const CurveSet& deformed, std::span<const float> curve_values,
                    std::span<const std::uint8_t> uncaptured);
  void update_skin(const Mesh& skin, std::span<const Vec3f> positions);
  void update_guides(const CurveSet& guides);
  /// Debug geometry as built by hair::build_debug_geometry: prim `debug_role` chooses the
  /// colour, prim `weight` labels each captured guide, point `extrapolated` marks extensions.
  void update_selection(const CurveSet& debug_geometry);
  void update_status(const std::string& text);
  void set_help(const std::string& text, bool visible);
  void set_visible(Layer layer, bool visible);
  bool visible(Layer layer) const;

  void reset_camera();
  /// Turns the camera about the scene's vertical axis by `degrees`.
  void orbit(double degrees);
  /// While the camera moves, a groom of more than `curves` curves is drawn thinned to about
  /// that many (every k-th curve), and in full again when the motion stops. 0 disables it.
  void set_interaction_lod(int curves);
  /// Draws the thinned groom (as during camera motion) or the full one.
  void set_interacting(bool interacting);
  void render();
  /// Writes the current image as PNG.
  void save_png(const std::filesystem::path& path);

  /// Pixel box of the selection's pieces with `role` ("guide_rest", "guide_anim", "curve", ...).
  ScreenBox selection_box(const std::string& role);
  /// The groom curve (index into the last update_groom) drawn at pixel (x, y), or -1.
  int pick_curve(int x, int y);

  /// Shows a frame slider over [first, last] at `value`; `on_change` gets the rounded frame
  /// when the user drags it (interactive runs only).
  void set_frame_slider(int first, int last, int value, std::function<void(int frame)> on_change);
  void set_frame_slider_value(int value);

  /// Runs the interactive loop; `on_key` gets VTK key symbols, `on_pick` the picked curve,
  /// `on_tick` is called about 24 times a second (playback); each is followed by a render.
  void run(const std::function<void(const std::string& key)>& on_key,
           const std::function<void(int curve)>& on_pick, const std::function<void()>& on_tick);
  /// Ends run() (from a callback).
  void quit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair::viewer
