// `hairdeform demo`: builds the built-in scene, writes its inputs, deforms every frame.
#pragma once

#include <string>

namespace hair::app {

/// Runs the demo into `out_dir`; `frames`, `curves` and `guides` scale the scene (0: defaults).
/// With `inputs_only` it writes `out_dir/inputs/` and stops.
void run_demo(const std::string& out_dir, int curves, int frames, int guides, bool inputs_only,
              bool progress);

}  // namespace hair::app
