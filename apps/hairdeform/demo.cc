#include "demo.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "hair/io/formats.h"
#include "hair/io/frames.h"
#include "hair/io/houdini.h"
#include "hair/scene/demo_scene.h"
#include "pipeline.h"

namespace hair::app {

void run_demo(const std::string& out_dir, int curves, int frames, int guides, bool inputs_only,
              bool progress) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  scene::DemoSceneOptions options;
  if (curves > 0) options.curves = curves;
  if (frames > 0) options.frames = frames;
  options.guides = guides > 0 ? guides : std::max(20, options.curves / 160);
  std::fprintf(stderr, "demo: building the scene (%d curves, %d guides, %d frames)...\n",
               options.curves, options.guides, options.frames);
  const scene::DemoScene scene = scene::make_demo_scene(options);

  const fs::path dir(out_dir);
  const fs::path inputs = dir / "inputs";
  const std::string groom = (inputs / "groom.bgeo.sc").string();
  const std::string guides_rest = (inputs / "guides_rest.bgeo.sc").string();
  const std::string guides_anim = (inputs / "guides_anim.$F4.bgeo.sc").string();
  const std::string skin_rest = (inputs / "skin_rest.obj").string();
  const std::string skin_anim = (inputs / "skin_anim.$F4.bgeo.sc").string();
  io::write_houdini(groom, io::from_curves(scene.groom), io::HoudiniEncoding::BinaryCompressed);
  io::write_houdini(guides_rest, io::from_curves(scene.guides_rest),
                    io::HoudiniEncoding::BinaryCompressed);
  io::write_geometry(skin_rest, io::from_mesh(scene.skin_rest));
  for (int f = 0; f < options.frames; ++f) {
    io::write_houdini(io::expand_frame_path(guides_anim, f + 1),
                      io::from_curves(scene.guides_anim[f]), io::HoudiniEncoding::BinaryCompressed);
    Mesh skin = scene.skin_rest;
    std::copy(scene.skin_anim[f].begin(), scene.skin_anim[f].end(),
              skin.positions_for_write().begin());
    io::write_houdini(io::expand_frame_path(skin_anim, f + 1), io::from_mesh(skin),
                      io::HoudiniEncoding::BinaryCompressed);
  }

  if (inputs_only) {
    std::printf("demo: the scene's inputs are in %s\n", inputs.string().c_str());
    return;
  }

  DeformJob job;
  job.groom = groom;
  job.guides_rest = guides_rest;
  job.guides_anim = guides_anim;
  for (int f = 1; f <= options.frames; ++f) job.frames.push_back(f);
  job.out = {(dir / "groom.$F4.bgeo.sc").string(), (dir / "vtk" / "groom.$F4.vtp").string()};
  job.uncaptured_out = (dir / "uncaptured.$F4.bgeo.sc").string();
  job.debug_out = (dir / "debug.$F4.bgeo.sc").string();
  job.skin_rest = skin_rest;
  job.skin_anim = skin_anim;
  job.params.fps = options.fps;
  job.params.debug = DebugMode::GuideSelection;
  // A few curves to inspect: one next to a guide source, others spread over the groom.
  job.params.debug_ids = {scene.guide_sources.front() + 1, options.curves / 3,
                          (2 * options.curves) / 3 + 7};
  job.report = (dir / "report.json").string();
  job.progress = progress;
  std::fprintf(stderr, "demo: deforming %d frames...\n", options.frames);
  run_deform(job);

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "demo: done in %.1f s. Wrote into %s:\n"
      "  inputs/                 the scene: groom, rest and animated guides (with v, accel), skin\n"
      "  groom.####.bgeo.sc      deformed groom, frames 1-%d (Houdini)\n"
      "  vtk/groom.pvd           the same as VTK files, for ParaView or hairdeform-view\n"
      "  uncaptured.####.bgeo.sc curves no guide captured, at rest\n"
      "  debug.####.bgeo.sc      guide selection of curves %lld, %lld, %lld (rest blue, deformed "
      "red)\n"
      "  report.json             capture statistics and per-frame timings\n"
      "Look at it: hairdeform-view %s (click curves to see their guides), or open %s/vtk/groom.pvd "
      "in ParaView.\n"
      "Re-run by hand: hairdeform deform --groom %s --guides-rest %s --guides-anim '%s' --frames "
      "1-%d "
      "--skin-rest %s --skin-anim '%s' --out 'out/groom.$F4.bgeo.sc'\n",
      seconds, out_dir.c_str(), options.frames, static_cast<long long>(job.params.debug_ids[0]),
      static_cast<long long>(job.params.debug_ids[1]),
      static_cast<long long>(job.params.debug_ids[2]), out_dir.c_str(), out_dir.c_str(),
      groom.c_str(), guides_rest.c_str(), guides_anim.c_str(), options.frames, skin_rest.c_str(),
      skin_anim.c_str());
}

}  // namespace hair::app
