// `hairdeform demo --scene bear|ponytail`: the deformer on real third-party grooms from
// data/ (data/README.md). Guides are chosen from the fur and moved with the skin; the full fur is
// deformed from them and compared with moving every strand rigidly with its own skin triangle.
#pragma once

#include <filesystem>
#include <string>

namespace hair::app {

/// Runs the named scene ("bear" or "ponytail") from `data_dir` (the shared data folder) into
/// `out_dir`. Throws std::invalid_argument for an unknown name, io::IoError for missing data.
/// `guides` > 0 overrides the scene's guide count.
void run_real_scene(const std::string& name, const std::filesystem::path& data_dir,
                    const std::string& out_dir, int guides, bool progress);

/// The data folder: $HAIRDEFORM_DATA, else data/ of the checkout the program was built from, else
/// data/ in a folder above the executable or in the working folder.
std::filesystem::path default_data_dir(const char* argv0);

}  // namespace hair::app
