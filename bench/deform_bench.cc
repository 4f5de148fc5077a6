// Benchmarks of the per-frame deformer on a generated groom: 150,000 curves x 32 points driven by
// 1,000 guides (K = 4), capture once, then each displacement mode per frame (file I/O excluded),
// plus a stream copy over the same number of bytes as a memory-bandwidth reference.
// Run through scripts/bench.sh, which prints the figures and can write them as JSON.
#include <benchmark/benchmark.h>
#include <blosc.h>
#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>

#include "hair/deform.h"
#include "hair/io/formats.h"
#include "hair/io/geometry.h"
#include "hair/io/houdini.h"
#include "hair/large_pages.h"
#include "hair/node.h"
#include "hair/scene/demo_scene.h"
#include "hair/skin.h"
#include "hair/velocity.h"

namespace {

using namespace hair;

struct Fixture {
  scene::DemoScene scene;
  Params params;
  Capture capture;
  GuideRest rest;
  Binding binding;
  /// The deformed points, and the v and accel of BM_Velocity (written alone by
  /// BM_MotionWrites), on large pages as the command line keeps them (FrameWorkspace).
  LargeVector<Vec3f> out;
  LargeVector<Vec3f> velocity;
  LargeVector<Vec3f> acceleration;
  GuideState state;
  /// The guides' motion per frame and its workspace (BM_GuideMotion, BM_Velocity).
  MotionWorkspace motion_workspace;
  GuideMotion motion;
};

Fixture& fixture() {
  static std::unique_ptr<Fixture> f = [] {
    auto fx = std::make_unique<Fixture>();
    scene::DemoSceneOptions o;
    o.curves = 150000;
    if (const char* curves = std::getenv("HAIR_BENCH_CURVES")) o.curves = std::atoi(curves);
    o.min_points = 32;
    o.max_points = 32;
    o.guides = 1000;
    o.frames = 2;
    fx->scene = scene::make_demo_scene(o);
    fx->params.max_guides = 4;
    fx->capture = capture_guides(fx->scene.groom, fx->scene.guides_rest, fx->params);
    fx->rest = prepare_guides_rest(fx->scene.guides_rest, fx->capture, fx->params);
    fx->binding = bind_groom(fx->scene.groom, fx->capture, fx->rest, fx->params);
    fx->out.resize(fx->scene.groom.points_num());
    fx->velocity.resize(fx->out.size());
    fx->acceleration.resize(fx->out.size());
    return fx;
  }();
  return *f;
}

/// The fixture's parameters in swing_slide (the mode of the velocity figures).
Params slide_params(const Fixture& f) {
  Params p = f.params;
  p.mode = DeformMode::SwingSlide;
  return p;
}

void set_counters(benchmark::State& state) {
  const Fixture& f = fixture();
  state.counters["curves"] = f.scene.groom.curves_num();
  state.counters["points"] = f.scene.groom.points_num();
  state.counters["guides"] = f.scene.guides_rest.curves_num();
  state.counters["points_per_s"] = benchmark::Counter(
      double(f.scene.groom.points_num()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Capture(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    Capture c = capture_guides(f.scene.groom, f.scene.guides_rest, f.params);
    benchmark::DoNotOptimize(c.weights.data());
  }
  set_counters(state);
}

/// One frame per iteration: the guides prepared for the second frame, then deform_groom.
void deform_frames(benchmark::State& state, Fixture& f, const Params& p) {
  const CurveSet& anim = f.scene.guides_anim[1];
  for (auto _ : state) {
    prepare_guides_anim(f.rest, anim, p, f.state);
    deform_groom({f.scene.groom, f.capture, f.binding, f.rest, f.state, p}, {f.out});
    benchmark::DoNotOptimize(f.out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state);
}

void BM_Deform(benchmark::State& state) {
  Fixture& f = fixture();
  Params p = f.params;
  p.mode = static_cast<DeformMode>(state.range(0));
  deform_frames(state, f, p);
}

/// swing_slide with the twist parameter: the scalar path (no SIMD kernel), whose blend and
/// displacement are the reference deformer's functions.
void BM_DeformTwisted(benchmark::State& state) {
  Fixture& f = fixture();
  Params p = slide_params(f);
  p.use_twist = true;
  p.twist = 0.8;
  deform_frames(state, f, p);
}

/// swing_slide with the quality statistics the command line reports (DeformStats).
void BM_DeformWithStats(benchmark::State& state) {
  Fixture& f = fixture();
  const Params p = slide_params(f);
  const CurveSet& anim = f.scene.guides_anim[1];
  DeformStats stats;
  for (auto _ : state) {
    prepare_guides_anim(f.rest, anim, p, f.state);
    deform_groom({f.scene.groom, f.capture, f.binding, f.rest, f.state, p},
                 {.positions = f.out, .stats = &stats});
    benchmark::DoNotOptimize(f.out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state);
}

/// The per-frame guide preparation alone (part of every BM_Deform figure).
void BM_PrepareGuides(benchmark::State& state) {
  Fixture& f = fixture();
  const CurveSet& anim = f.scene.guides_anim[1];
  for (auto _ : state) {
    prepare_guides_anim(f.rest, anim, f.params, f.state);
    benchmark::DoNotOptimize(f.state.points4.data());
  }
  set_counters(state);
}

/// The per-frame guide motion alone (neighbouring states, angular velocity and acceleration;
/// part of the BM_Velocity figure).
void BM_GuideMotion(benchmark::State& state) {
  Fixture& f = fixture();
  const Params p = slide_params(f);
  const CurveSet& anim = f.scene.guides_anim[1];
  prepare_guides_anim(f.rest, anim, p, f.state);
  for (auto _ : state) {
    compute_guide_motion(f.rest, anim, f.state, p, f.motion_workspace, f.motion);
    benchmark::DoNotOptimize(f.motion.packed.data());
  }
  set_counters(state);
}

/// One frame per iteration of swing_slide with v and accel transferred (the guides carry
/// both), the roots on `root_targets` when given; `before` runs first in each frame (the skin's
/// attachment points).
template <class Before>
void velocity_frames(benchmark::State& state, std::span<const Vec3f> root_targets,
                     const Before& before) {
  Fixture& f = fixture();
  const Params p = slide_params(f);
  const CurveSet& anim = f.scene.guides_anim[1];
  for (auto _ : state) {
    prepare_guides_anim(f.rest, anim, p, f.state);
    compute_guide_motion(f.rest, anim, f.state, p, f.motion_workspace, f.motion);
    before();
    deform_groom({f.scene.groom, f.capture, f.binding, f.rest, f.state, p, root_targets, &f.motion},
                 {f.out, f.velocity, f.acceleration});
    benchmark::DoNotOptimize(f.velocity.data());
    benchmark::ClobberMemory();
  }
  set_counters(state);
}

void BM_Velocity(benchmark::State& state) {
  velocity_frames(state, {}, [] {});
}

/// Copies per point as many bytes as the deformer must touch (16 read: offset + arc length;
/// written in place of 12), as the hardware floor for the same traffic.
void BM_StreamCopy(benchmark::State& state) {
  Fixture& f = fixture();
  const std::size_t bytes = std::size_t(f.scene.groom.points_num()) * 16;
  // On large pages like the outputs it is the floor for.
  static LargeVector<char> src(bytes, 1), dst(bytes, 0);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), bytes);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.counters["bytes"] = double(bytes);
}

/// Sets every coordinate of `points` to x, in parallel, with non-temporal stores where the
/// address allows (as the velocity transport writes).
void stream_fill(LargeVector<Vec3f>& points, float x) {
  float* const data = points.data()->data();
  const std::size_t floats = points.size() * 3;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, floats, 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::size_t i = r.begin();
#if defined(__SSE2__)
                      for (; i < r.end() && (reinterpret_cast<std::uintptr_t>(data + i) & 15) != 0;
                           ++i)
                        data[i] = x;
                      const __m128 v = _mm_set1_ps(x);
                      for (; i + 4 <= r.end(); i += 4) _mm_stream_ps(data + i, v);
                      _mm_sfence();
#endif
                      for (; i < r.end(); ++i) data[i] = x;
                    });
}

/// Writes v and accel for every point (24 bytes per point) and nothing else, on every thread and
/// past the caches as the transport writes them: the memory traffic the velocity pass adds to
/// swing_slide at the least, for reading BM_Velocity against.
void BM_MotionWrites(benchmark::State& state) {
  Fixture& f = fixture();
  float x = 0.0f;
  for (auto _ : state) {
    x += 1.0f;
    stream_fill(f.velocity, x);
    stream_fill(f.acceleration, -x);
    benchmark::DoNotOptimize(f.velocity.data());
    benchmark::DoNotOptimize(f.acceleration.data());
    benchmark::ClobberMemory();
  }
}

/// One frame as the node cooks it (`cook_frame`: guide preparation, deformation, output 1
/// gathered), swing_slide: what the Python module's `Deformer.cook` runs, for reading its
/// figure (bench/python_bench.py) against.
void BM_CookFrame(benchmark::State& state) {
  Fixture& f = fixture();
  static const NodeSetup setup =
      setup_node(f.scene.groom, f.scene.guides_rest, nullptr, slide_params(f));
  static FrameWorkspace workspace;
  static FrameResult result;
  const CurveSet& anim = f.scene.guides_anim[1];
  for (auto _ : state) {
    cook_frame(setup, f.scene.groom, f.scene.guides_rest, anim, nullptr, {}, workspace, result);
    benchmark::DoNotOptimize(result.deformed.positions().data());
    benchmark::ClobberMemory();
  }
  set_counters(state);
}

/// The scene as the command line cooks it: the skin's roots, v and accel, swing_slide.
struct SkinScene {
  NodeSetup setup;
  std::vector<Vec3f> root_targets;
  FrameWorkspace workspace;
  FrameResult result;
};

SkinScene& skin_scene() {
  static std::unique_ptr<SkinScene> s = [] {
    Fixture& f = fixture();
    auto made = std::make_unique<SkinScene>();
    made->setup =
        setup_node(f.scene.groom, f.scene.guides_rest, &f.scene.skin_rest, slide_params(f));
    made->root_targets.resize(f.scene.groom.curves_num());
    return made;
  }();
  return *s;
}

/// The kernel's figure for the scene of BM_Cook: BM_Velocity with the roots on the animated
/// skin (guide preparation, guide motion, skin attachment points, deform_groom with v and
/// accel into buffers of its own).
void BM_KernelSkinVelocity(benchmark::State& state) {
  Fixture& f = fixture();
  SkinScene& k = skin_scene();
  velocity_frames(state, k.root_targets, [&] {
    skin_attachment_points(f.scene.skin_rest, f.scene.skin_anim[1], k.setup.skin, k.root_targets);
  });
}

/// `cook_frame` as the command line runs it on that scene (skin, v and accel, output 1 built):
/// the cook_ms figure, read against BM_KernelSkinVelocity.
void BM_Cook(benchmark::State& state) {
  Fixture& f = fixture();
  SkinScene& k = skin_scene();
  const CurveSet& anim = f.scene.guides_anim[1];
  for (auto _ : state) {
    cook_frame(k.setup, f.scene.groom, f.scene.guides_rest, anim, &f.scene.skin_rest,
               f.scene.skin_anim[1], k.workspace, k.result);
    benchmark::DoNotOptimize(k.result.deformed.positions().data());
    benchmark::ClobberMemory();
  }
  set_counters(state);
}

/// The frame of BM_Cook converted for writing, the folder the writers write into, and the
/// bytes each format wrote (for the floors, which move the same bytes).
struct WriteScene {
  io::Geometry frame;
  std::filesystem::path folder;
  std::vector<std::uint8_t> bgeo_payload;  ///< the uncompressed .bgeo the .sc blocks hold
  std::map<std::string, std::size_t> written;

  ~WriteScene() {
    std::error_code ignored;
    std::filesystem::remove_all(folder, ignored);
  }
};

WriteScene& write_scene() {
  static std::unique_ptr<WriteScene> w = [] {
    Fixture& f = fixture();
    SkinScene& k = skin_scene();
    cook_frame(k.setup, f.scene.groom, f.scene.guides_rest, f.scene.guides_anim[1],
               &f.scene.skin_rest, f.scene.skin_anim[1], k.workspace, k.result);
    auto made = std::make_unique<WriteScene>();
    made->frame = io::from_curves(k.result.deformed);
    made->bgeo_payload = io::encode_houdini(made->frame, io::HoudiniEncoding::Binary);
    const char* dir = std::getenv("HAIR_BENCH_WRITE_DIR");
    made->folder =
        std::filesystem::path(dir != nullptr ? dir : std::filesystem::temp_directory_path()) /
        ("hairdeform_write_bench_" + std::to_string(getpid()));
    std::filesystem::create_directories(made->folder);
    return made;
  }();
  return *w;
}

/// One format's writer on the frame (write_geometry: convert, encode, compress, write to a
/// temporary name, rename), `write_mb_s` = file bytes / seconds.
void BM_Write(benchmark::State& state, const char* suffix) {
  WriteScene& w = write_scene();
  const std::filesystem::path path = w.folder / (std::string("frame") + suffix);
  for (auto _ : state) io::write_geometry(path, w.frame, nullptr);
  const std::size_t bytes = std::filesystem::file_size(path);
  w.written[suffix] = bytes;
  state.counters["bytes"] = double(bytes);
  state.counters["write_mb_s"] =
      benchmark::Counter(double(bytes) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  std::filesystem::remove(path);
}

/// Floor: memcpy of as many bytes as the .bgeo.sc file holds.
void BM_WriteFloorMemcpy(benchmark::State& state) {
  WriteScene& w = write_scene();
  const std::size_t bytes = w.written.at(".bgeo.sc");
  std::vector<char> src(bytes, 1), dst(bytes, 0);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), bytes);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.counters["mb_s"] =
      benchmark::Counter(double(bytes) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

/// Floor: libblosc compressing the .bgeo payload as the .sc blocks hold it (1 MiB blocks, LZ4,
/// level 9, byte shuffle of 4-byte items), the blocks in parallel.
void BM_WriteFloorBlosc(benchmark::State& state) {
  WriteScene& w = write_scene();
  constexpr std::size_t kBlock = 1 << 20;
  const std::vector<std::uint8_t>& payload = w.bgeo_payload;
  const std::size_t blocks = (payload.size() + kBlock - 1) / kBlock;
  std::vector<std::uint8_t> out(blocks * (kBlock + BLOSC_MAX_OVERHEAD));
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
      const std::size_t n = std::min(kBlock, payload.size() - b * kBlock);
      blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, n, payload.data() + b * kBlock,
                         out.data() + b * (kBlock + BLOSC_MAX_OVERHEAD),
                         kBlock + BLOSC_MAX_OVERHEAD, "lz4", 0, 1);
    });
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["payload_bytes"] = double(payload.size());
}

/// Floor: writing as many bytes as the .bgeo.sc file holds into a new file of the output folder.
void BM_WriteFloorFile(benchmark::State& state) {
  WriteScene& w = write_scene();
  const std::size_t bytes = w.written.at(".bgeo.sc");
  const std::vector<char> data(bytes, 7);
  const std::filesystem::path path = w.folder / "floor.bin";
  for (auto _ : state) {
    std::FILE* file = std::fopen(path.c_str(), "wb");
    std::fwrite(data.data(), 1, bytes, file);
    std::fclose(file);
    std::filesystem::remove(path);
  }
  state.counters["mb_s"] =
      benchmark::Counter(double(bytes) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_PeakMemory(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(fixture().out.data());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["peak_rss_mb"] = double(usage.ru_maxrss) / 1024.0;
}

BENCHMARK(BM_Capture)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_Deform)
    ->Arg(int(DeformMode::Translate))
    ->Arg(int(DeformMode::SwingPinned))
    ->Arg(int(DeformMode::SwingSlide))
    ->ArgName("mode")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_DeformTwisted)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_DeformWithStats)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_PrepareGuides)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_GuideMotion)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_Velocity)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_StreamCopy)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_MotionWrites)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_PeakMemory)->Iterations(1);
// After the peak: its second node set-up is not the deformer's memory.
BENCHMARK(BM_CookFrame)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_KernelSkinVelocity)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_Cook)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Write, bgeo_sc, ".bgeo.sc")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Write, vtp, ".vtp")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Write, usda, ".usda")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_WriteFloorMemcpy)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_WriteFloorBlosc)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_WriteFloorFile)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

int main(int argc, char** argv) {
  // Which compiled blend the figures are of.
  benchmark::AddCustomContext("blend_kernel", hair::blend_kernel_name());
  // HAIR_BENCH_WRITE_SCENE=DIR writes the benchmark's scene (groom, rest guides, the animated
  // guides the frames are cooked from) as .bgeo.sc for the Python and Blender benchmarks.
  if (const char* dir = std::getenv("HAIR_BENCH_WRITE_SCENE")) {
    const Fixture& f = fixture();
    const std::filesystem::path out(dir);
    hair::io::write_geometry(out / "groom.bgeo.sc", hair::io::from_curves(f.scene.groom), nullptr);
    hair::io::write_geometry(out / "guides_rest.bgeo.sc",
                             hair::io::from_curves(f.scene.guides_rest), nullptr);
    hair::io::write_geometry(out / "guides_anim.bgeo.sc",
                             hair::io::from_curves(f.scene.guides_anim[1]), nullptr);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
