// shadelab_bench: both cores side by side over scenes × shading × resolution, against the
// ray-cast core's floor (Embree visibility alone) and against llvmpipe, in one run.
//
//   shadelab_bench [--full | --scene SCENE.toml|MODEL …] [Google Benchmark flags…]
//
// Names: render/<scene>/<mode>/<W>x<H>/<core>/threads:<n>,
// floor/<scene>/<W>x<H>/tile:<t>/packet:<w>/threads:<n> (embree_floor.h),
// llvmpipe/<scene>/<mode>/<W>x<H>, build/<scene>, prepare/<scene>/<mode>. Without --full the
// quick set: every target of docs/performance.md's table at 1920×1080, and the sphere sweep for the
// crossover at each resolution (Gouraud; and the scanline core's Phong against llvmpipe's at
// 1080p and 4K). With --scene, the user's scenes instead: each one's
// floor and ray-cast frames in every mode at its own image size (the scene's label is its file
// name without .toml). bench/summarize.py turns the JSON into the tables.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/stats.h"
#include "base/stopwatch.h"
#include "cores/embree_isa.h"
#include "cores/scanline.h"
#include "embree_floor.h"
#include "frame/film.h"
#include "frame/frame_renderer.h"
#include "shadelab/names.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/image.h"
#include "shadelab/scene.h"
#include "tile/tiles.h"
#ifdef SHADELAB_HAVE_OSMESA
#include "llvmpipe.h"
#endif

namespace shadelab::bench {
namespace {

struct Resolution {
  int width, height;
};
constexpr Resolution kResolutions[] = {{640, 360}, {1920, 1080}, {3840, 2160}};

// Sphere tessellations t (stacks t, slices 2t: 4t(t − 1) triangles): 80 … 4·10⁶, and 16k.
constexpr int kSphereStacks[] = {5, 16, 64, 160, 400, 1000};

std::string sphere_name(int stacks) {
  return fmt::format("sphere{}", 4 * stacks * (stacks - 1));
}

// A bench scene by its key, or a user's scene (--scene: what `shadelab render` takes), with its
// file's render options.
SceneFile make_scene(const std::string& name) {
  if (name.find(':') == std::string::npos && name != "teapot" && name != "bunny")
    return load_any_scene(name);
  if (name == "teapot" || name == "bunny")
    return load_scene(std::string(SHADELAB_SOURCE_DIR) + "/scenes/" + name + ".toml");
  const int stacks = std::stoi(name.substr(name.find(':') + 1));
  return parse_scene(fmt::format(R"(
ambient = [0.1, 0.1, 0.1]
[camera]
eye = [0, 0.6, 3.2]
look_at = [0, 0, 0]
fov_y = 40
[materials.plastic]
ka = [0.7, 0.2, 0.2]
kd = [0.7, 0.2, 0.2]
ks = [0.5, 0.5, 0.5]
ns = 40
[[lights]]
position = [-3, 4, 5]
[[lights]]
type = "directional"
direction = [1, -0.5, -1]
intensity = [0.3, 0.3, 0.3]
[[objects]]
shape = "sphere"
stacks = {}
slices = {}
material = "plastic"
)",
                                 stacks, 2 * stacks),
                     name, ".");
}

// A core built for the steady state the benchmarks time (many frames): the ray-cast core's auto
// quality, never the compact BVH a single still of a large mesh gets (raycast.h).
FrameOptions steady_state(Core core) {
  return FrameOptions().with_core(core).with_expected_frames(
      std::numeric_limits<double>::infinity());
}

// One scene prepared for one mode, with its BVH, kept while benchmarks of that scene run.
struct Prepared {
  SceneFile scene;
  PreparedScene ps;
  std::shared_ptr<TileKernel> raycast;
  double prepare_seconds = 0, build_seconds = 0;
};

class Cache {
 public:
  // `key` is "teapot", "bunny" or "sphere:<stacks>".
  Prepared& get(const std::string& key, ShadingMode mode) {
    if (key != current_) items_.clear(), current_ = key;  // one scene's worth of memory at a time
    auto& slot = items_[int(mode)];
    if (!slot) {
      slot = std::make_unique<Prepared>();
      slot->scene = make_scene(key);
      slot->scene.render.shading = mode;
      const Stopwatch p;
      slot->ps = prepare(slot->scene);
      slot->prepare_seconds = p.seconds();
      const Stopwatch b;
      slot->raycast = make_kernel(slot->ps, steady_state(Core::Raycast));
      slot->build_seconds = b.seconds();
    }
    return *slot;
  }
  // Points the prepared camera at W×H (prepare depends on the image size only through it).
  static void set_resolution(Prepared& p, int width, int height) {
    p.ps.camera = make_camera_frame(p.scene.scene.camera, width, height, p.ps.camera.near);
  }

 private:
  std::string current_;
  std::map<int, std::unique_ptr<Prepared>> items_;
};

Cache& cache() {
  static Cache c;
  return c;
}

void set_rates(benchmark::State& state, const Prepared& p, int width, int height) {
  const double pixels = double(width) * height;
  state.counters["Mpixels/s"] =
      benchmark::Counter(pixels * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Msamples/s"] =
      benchmark::Counter(pixels * p.ps.spp * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["triangles"] = double(p.ps.triangle_count());
}

const char* mode_name(ShadingMode m) {
  return name_of(m);
}

// A core's frame through the one frame loop (FrameRenderer), in the steady state: the core and
// the framebuffer kept from frame to frame, as llvmpipe's are, after an untimed warm-up frame.
void register_render(const std::string& key, const std::string& label, ShadingMode mode,
                     Resolution r, Core core, int threads) {
  const std::string name = fmt::format("render/{}/{}/{}x{}/{}/threads:{}", label, mode_name(mode),
                                       r.width, r.height, name_of(core), threads);
  benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
    Prepared& p = cache().get(key, mode);
    Cache::set_resolution(p, r.width, r.height);
    // One BVH for every resolution; the scanline core bins for each frame anyway.
    const std::shared_ptr<TileKernel> kernel =
        core == Core::Raycast ? p.raycast : make_kernel(p.ps, steady_state(core));
    FrameRenderer renderer(p.ps, kernel, threads, true);
    for (auto _ : state) renderer.render();
    benchmark::DoNotOptimize(renderer.image().pixels.data());
    set_rates(state, p, r.width, r.height);
    // Where the time goes (outside the timed loop): medians of five frames timed by stage.
    renderer.time_stages(true);
    std::vector<FrameStages> frames(5);
    for (FrameStages& f : frames) renderer.render(), f = renderer.stages();
    const auto median_ms = [&](double FrameStages::*stage) {
      std::vector<double> v;
      for (const FrameStages& f : frames) v.push_back(f.*stage * 1e3);
      return median(v);
    };
    state.counters["begin_ms"] = median_ms(&FrameStages::begin);
    state.counters["trace_ms"] = median_ms(&FrameStages::trace);
    state.counters["shade_ms"] = median_ms(&FrameStages::shade);
    state.counters["resolve_ms"] = median_ms(&FrameStages::resolve);
  })->UseRealTime()->Unit(benchmark::kMillisecond);
}

// The floor (embree_floor.h): a minimal Embree loop over the same triangles and camera. The
// docs/performance.md's ratios take the fastest of its tile sizes and packet shapes.
void register_floor(const std::string& key, const std::string& label, Resolution r, int threads,
                    int tile, int packet_w, bool image_prims = true) {
  const std::string name =
      fmt::format("floor/{}/{}x{}/tile:{}/packet:{}{}/threads:{}", label, r.width, r.height, tile,
                  packet_w, image_prims ? "" : "/tile_prims", threads);
  benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
    Prepared& p = cache().get(key, ShadingMode::Flat);
    Cache::set_resolution(p, r.width, r.height);
    EmbreeFloor floor(p.ps.positions, p.ps.triangles,
                      FloorOptions{tile, packet_w, p.ps.triangle_count() < (1u << 18), threads,
                                   image_prims});
    benchmark::DoNotOptimize(floor.frame(p.ps.camera));  // warm-up, as for render
    for (auto _ : state) benchmark::DoNotOptimize(floor.frame(p.ps.camera));
    set_rates(state, p, r.width, r.height);
  })->UseRealTime()->Unit(benchmark::kMillisecond);
}

// The ray-cast core's own visibility, as a floor too: its trace_tile over the one schedule
// into each thread's tile of hits, no shading, no framebuffer.
void register_core_floor(const std::string& key, const std::string& label, Resolution r,
                         int threads) {
  const std::string name =
      fmt::format("floor/{}/{}x{}/core/threads:{}", label, r.width, r.height, threads);
  benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
    Prepared& p = cache().get(key, ShadingMode::Flat);
    Cache::set_resolution(p, r.width, r.height);
    const int ts = p.raycast->tile_size();
    std::vector<SampleBuffer> scratch(std::size_t(resolve_threads(threads)));
    for (SampleBuffer& b : scratch) b.resize(std::size_t(ts) * ts * p.ps.spp, false);
    std::vector<std::size_t> hit_count(scratch.size() * 8, 0);  // 64 bytes apart
    const auto frame = [&] {
      for_each_tile(r.width, r.height, ts, threads, [&](const Tile& tile, int t) {
        TileHits hits = scratch[std::size_t(t)].hits();
        p.raycast->trace_tile(tile, hits);
        const std::size_t n = tile.pixels() * std::size_t(p.ps.spp);
        std::size_t hit = 0;
        for (std::size_t i = 0; i < n; ++i) hit += hits.prim[i] != kMiss;
        hit_count[std::size_t(t) * 8] += hit;
      });
    };
    frame();  // warm-up
    for (auto _ : state) frame();
    benchmark::DoNotOptimize(hit_count.data());
    set_rates(state, p, r.width, r.height);
  })->UseRealTime()->Unit(benchmark::kMillisecond);
}

// The floor's variants: Embree's tutorials' 8×8 tiles of 4×4 (or 8×2) packets, 32×32 tiles, and
// the core's own visibility. The ratios take the fastest.
void register_floors(const std::string& key, const std::string& label, Resolution r, int threads) {
  for (int tile : {8, 32})
    for (int packet_w : {4, 8}) register_floor(key, label, r, threads, tile, packet_w);
  register_floor(key, label, r, threads, 32, 4, false);
  register_core_floor(key, label, r, threads);
}

// With `shadow_map` N > 0: Phong with the scene's first shadowing light's shadows from GL's own
// cube map of N² faces, rendered every frame (the peer of the scanline core's shadowed frame).
void register_llvmpipe(const std::string& key, const std::string& label, ShadingMode mode,
                       Resolution r, int shadow_map = 0) {
#ifdef SHADELAB_HAVE_OSMESA
  const std::string name =
      shadow_map > 0 ? fmt::format("llvmpipe/{}/{}/{}x{}/shadow_map:{}", label, mode_name(mode),
                                   r.width, r.height, shadow_map)
                     : fmt::format("llvmpipe/{}/{}/{}x{}", label, mode_name(mode), r.width, r.height);
  benchmark::RegisterBenchmark(name.c_str(),
                               [=](benchmark::State& state) {
                                 Prepared& p = cache().get(
                                     key, ShadingMode::Phong);  // GL needs the vertex normals
                                 Cache::set_resolution(p, r.width, r.height);
                                 Llvmpipe gl(p.ps, mode, r.width, r.height, shadow_map);
                                 for (auto _ : state) gl.draw();
                                 set_rates(state, p, r.width, r.height);
                                 state.counters["first_frame_ms"] = 1e3 * gl.first_frame_seconds();
                               })
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond);
#else
  (void)key, (void)label, (void)mode, (void)r, (void)shadow_map;
#endif
}

// BVH build and prepare, timed once each (they are not per-frame work), with memory.
void register_setup(const std::string& key, const std::string& label) {
  benchmark::RegisterBenchmark(fmt::format("build/{}", label).c_str(),
                               [=](benchmark::State& state) {
                                 Prepared& p = cache().get(key, ShadingMode::Flat);
                                 for (auto _ : state) {
                                   const Stopwatch b;
                                   const auto core =
                                       make_kernel(p.ps, FrameOptions().with_core(Core::Raycast));
                                   state.SetIterationTime(b.seconds());
                                   state.counters["embree_peak_MB"] =
                                       double(core->peak_bytes()) / (1 << 20);
                                 }
                                 const double mtri = double(p.ps.triangle_count()) * 1e-6;
                                 state.counters["triangles"] = double(p.ps.triangle_count());
                                 state.counters["Mtriangles/s"] = benchmark::Counter(
                                     mtri, benchmark::Counter::kIsIterationInvariantRate);
                               })
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3)
      ->Repetitions(1);  // not per frame
  for (ShadingMode mode : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong}) {
    benchmark::RegisterBenchmark(fmt::format("prepare/{}/{}", label, mode_name(mode)).c_str(),
                                 [=](benchmark::State& state) {
                                   Prepared& p = cache().get(key, mode);
                                   std::size_t bytes = 0;
                                   for (auto _ : state) {
                                     const Stopwatch t;
                                     const PreparedScene ps = prepare(p.scene);
                                     state.SetIterationTime(t.seconds());
                                     bytes = ps.positions.capacity() * sizeof(glm::vec3) +
                                             ps.triangles.capacity() * sizeof(glm::uvec3) +
                                             ps.material_of.capacity() * 4 +
                                             ps.cache.face_colour.capacity() * sizeof(glm::vec3) +
                                             ps.cache.corner_normal.capacity() * sizeof(glm::vec3) +
                                             ps.cache.corner_colour.capacity() * sizeof(glm::vec3) +
                                             ps.cache.face_sign.capacity() * sizeof(float);
                                   }
                                   state.counters["prepared_MB"] = double(bytes) / (1 << 20);
                                   state.counters["triangles"] = double(p.ps.triangle_count());
                                 })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3)
        ->Repetitions(1);
  }
}

// The resolve floor: the frame's last stage alone. Every tile's colours (one sample a pixel, a
// gradient, as shading gives) are written into the float-RGB framebuffer by resolve_tile over
// the frame's own tile schedule, 12 bytes a pixel with the resolve's streaming stores. A frame
// whose spans are cheap is bound by these bytes: beside a fill-bound frame, its floor.
void register_resolve_floor(const std::string& label, Resolution r, int threads) {
  const std::string name =
      fmt::format("floor/{}/{}x{}/resolve/threads:{}", label, r.width, r.height, threads);
  benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
    constexpr int kTile = ScanlineCore::kTileSize;
    std::vector<float> plane(3 * std::size_t(kTile) * kTile);
    for (std::size_t i = 0; i < plane.size(); ++i) plane[i] = float(i % 97) / 97.f;
    const std::size_t n = std::size_t(kTile) * kTile;
    const TileColours colours{plane.data(), plane.data() + n, plane.data() + 2 * n};
    Image image = Image::uninitialized(r.width, r.height);
    const auto resolve = [&] {
      for_each_tile(r.width, r.height, kTile, threads,
                    [&](const Tile& tile, int) { resolve_tile(tile, 1, colours, image); });
    };
    resolve();  // the framebuffer's pages touched, as a warm frame finds them
    const Stopwatch clock;
    for (auto _ : state) {
      resolve();
      benchmark::DoNotOptimize(image.pixels.data());
    }
    state.counters["GB_per_s"] = double(state.iterations()) * double(image.pixels.size()) *
                                 sizeof(glm::vec3) / clock.seconds() * 1e-9;
  })->UseRealTime()->Unit(benchmark::kMillisecond);
}

// The sRGB encoding every value of an 8-bit output goes through (encode_srgb8): a 4K frame's
// 25M values from memory on 2 threads, as the writer encodes them, and a tile's 3,072 in L1 on one
// thread, as a framebuffer of bytes would encode each tile (docs/performance.md, "An 8-bit
// framebuffer"). The values are a smooth gradient, as shading gives.
void register_encode() {
  for (const bool tile : {false, true}) {
    const std::size_t n = tile ? 3 * 32 * 32 : std::size_t(3840) * 2160 * 3;
    const std::string name = tile ? "encode_srgb8/tile/threads:1" : "encode_srgb8/3840x2160/threads:2";
    benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
      std::vector<float> linear(n);
      for (std::size_t i = 0; i < n; ++i) linear[i] = float(i % 3840) / 3840.f;
      std::vector<std::uint8_t> codes(n);
      const ScopedThreads threads(tile ? 1 : 2);
      const Stopwatch clock;
      for (auto _ : state) {
        encode_srgb8(linear.data(), codes.data(), n);
        benchmark::DoNotOptimize(codes.data());
      }
      state.counters["ns_per_value"] = clock.seconds() * 1e9 / (double(state.iterations()) * double(n));
    })->UseRealTime()->Unit(tile ? benchmark::kMicrosecond : benchmark::kMillisecond);
  }
}

// A user's scene: the floor's variants and both cores in every mode (2 threads), llvmpipe's
// Gouraud and Phong (and Phong with shadows, where a point light casts them), and at 1 thread the ray-cast core's Gouraud and the scanline core's Phong,
// at the scene's own image size.
void register_user_scene(const std::string& path) {
  const std::string label = std::filesystem::path(path).stem().string();
  const SceneFile file = make_scene(path);
  const Scene& scene = file.scene;
  const Resolution r{scene.image.width, scene.image.height};
  register_floors(path, label, r, 2);
  register_resolve_floor(label, r, 2);
  for (ShadingMode mode : {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong})
    for (Core core : {Core::Raycast, Core::Scanline}) register_render(path, label, mode, r, core, 2);
  register_llvmpipe(path, label, ShadingMode::Gouraud, r);
  register_llvmpipe(path, label, ShadingMode::Phong, r);
  const bool shadows = std::any_of(scene.lights.begin(), scene.lights.end(),
                                   [](const LightDesc& l) { return l.shadows && !l.directional; });
  if (shadows)  // the scanline core's shadowed frames have their peer, at the scene's map size
    register_llvmpipe(path, label, ShadingMode::Phong, r, file.render.shadow_map);
  register_render(path, label, ShadingMode::Gouraud, r, Core::Raycast, 1);
  register_render(path, label, ShadingMode::Phong, r, Core::Scanline, 1);  // its thread scaling
  register_floor(path, label, r, 1, 32, 4);
  register_core_floor(path, label, r, 1);
}

void register_all(bool full) {
  register_encode();
  const Resolution hd{1920, 1080};
  const ShadingMode modes[] = {ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong};
  // The targets: teapot, bunny and the 16k sphere at 1920×1080, 1 spp, 2 threads (and 1).
  for (const std::string key : {"teapot", "bunny", "sphere:64"}) {
    const std::string label = key == "sphere:64" ? sphere_name(64) : key;
    register_setup(key, label);
    for (int threads : {2, 1}) {
      register_floors(key, label, hd, threads);
      for (ShadingMode mode : modes)
        for (Core core : {Core::Raycast, Core::Scanline})
          if (threads == 2 || mode == ShadingMode::Gouraud)
            register_render(key, label, mode, hd, core, threads);
    }
    register_llvmpipe(key, label, ShadingMode::Gouraud, hd);
    register_llvmpipe(key, label, ShadingMode::Phong, hd);
  }
  // The sweep: frame time against triangles at every resolution, for the crossover.
  for (int stacks : kSphereStacks) {
    const std::string key = fmt::format("sphere:{}", stacks), label = sphere_name(stacks);
    if (stacks != 64) register_setup(key, label);
    for (Resolution r : kResolutions) {
      for (ShadingMode mode : modes) {
        if (stacks == 64 && r.width == hd.width) continue;  // registered above
        // Quick: Gouraud for both cores; Phong for the scanline core against llvmpipe's GLSL
        // Phong at 1080p and 4K.
        const bool phong_pair = mode == ShadingMode::Phong && r.width >= hd.width;
        if (!full && mode != ShadingMode::Gouraud && !phong_pair) continue;
        for (Core core : {Core::Raycast, Core::Scanline})
          if (full || mode == ShadingMode::Gouraud || core == Core::Scanline)
            register_render(key, label, mode, r, core, 2);
        if (mode != ShadingMode::Flat) register_llvmpipe(key, label, mode, r);
      }
      if (stacks == kSphereStacks[0]) register_resolve_floor("framebuffer", r, 2);  // once a size
      if (!(stacks == 64 && r.width == hd.width)) {
        register_floor(key, label, r, 2, 32, 4);
        register_core_floor(key, label, r, 2);  // the floor is the faster of the two
      }
    }
  }
  if (full)
    for (const std::string key : {"teapot", "bunny"})
      for (Resolution r : kResolutions)
        if (r.width != hd.width)
          for (ShadingMode mode : modes)
            for (Core core : {Core::Raycast, Core::Scanline})
              register_render(key, key, mode, r, core, 2);
}

// The console report with the build type of what is timed. Google Benchmark's context says
// "Library was built as DEBUG" when the libbenchmark it links was compiled without NDEBUG
// (Debian's is): a fact about the timing loop's library, not about shadelab, which the line is
// taken to mean. This reporter drops that line and says how shadelab_bench itself was built.
class Reporter : public benchmark::ConsoleReporter {
 public:
  Reporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_Color : OO_None) {}

  bool ReportContext(const Context& context) override {
    std::ostream& err = GetErrorStream();
    std::ostringstream context_text;
    SetErrorStream(&context_text);
    const bool go_on = ConsoleReporter::ReportContext(context);
    SetErrorStream(&err);
    std::istringstream lines(context_text.str());
    for (std::string line; std::getline(lines, line);)
      if (line.find("Library was built as DEBUG") == std::string::npos) err << line << '\n';
#ifdef NDEBUG
    err << "shadelab_bench: built Release (NDEBUG), as ./run.sh builds it\n";
#else
    err << "***WARNING*** shadelab_bench was built without NDEBUG: its timings are not "
           "shadelab's\n";
#endif
    err << "shadelab_bench: built for -march=" << SHADELAB_MARCH_NAME << "; " << embree_summary()
        << "\n";
    return go_on;
  }
};

}  // namespace
}  // namespace shadelab::bench

int main(int argc, char** argv) {
  bool full = false;
  std::vector<std::string> scenes;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--full") == 0)
      full = true;
    else if (std::strcmp(argv[i], "--scene") == 0 && i + 1 < argc)
      scenes.push_back(argv[++i]);
    else
      args.push_back(argv[i]);
  }
#ifdef SHADELAB_HAVE_OSMESA
  shadelab::bench::Llvmpipe::set_threads(2);
#endif
  shadelab::enable_flush_to_zero();
  try {
    if (scenes.empty())
      shadelab::bench::register_all(full);
    else
      for (const std::string& path : scenes) shadelab::bench::register_user_scene(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shadelab_bench: %s\n", e.what());
    return 2;
  }
  // In the JSON too (its "context"), whatever the reporter: which kernels the figures are of.
  benchmark::AddCustomContext("shadelab_march", SHADELAB_MARCH_NAME);
  benchmark::AddCustomContext("embree", shadelab::embree_summary());
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  // Another --benchmark_format keeps Google Benchmark's own reporter.
  const bool console = std::none_of(args.begin(), args.end(), [](const char* a) {
    return a && std::strncmp(a, "--benchmark_format=", 19) == 0 &&
           std::strcmp(a, "--benchmark_format=console") != 0;
  });
  shadelab::bench::Reporter reporter;
  if (console)
    benchmark::RunSpecifiedBenchmarks(&reporter);
  else
    benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
