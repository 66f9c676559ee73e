#include "shadelab/names.h"
#include "shadelab/render.h"

#include <algorithm>

#include <fmt/format.h>

#include "base/memory.h"
#include "base/stats.h"
#include "base/stopwatch.h"
#include "cores/registry.h"
#include "frame/film.h"
#include "frame/frame_renderer.h"
#include "shadelab/error.h"
#include "shading/shading.h"

namespace shadelab {

SceneSize scene_size(const Scene& scene) {
  SceneSize z;
  std::vector<const Texture*> counted;  // a texture shared by materials or objects counts once
  for (const Object& o : scene.objects) {
    z.triangles += o.mesh.triangles.size();
    z.vertices += o.mesh.positions.size() + o.mesh.normals.size();
    for (const auto& t : o.mesh.textures)
      if (t && std::find(counted.begin(), counted.end(), t.get()) == counted.end())
        counted.push_back(t.get()), z.texture_bytes += t->bytes();
  }
  return z;
}

FrameMemory estimate_frame_memory(const Scene& scene, const RenderOptions& options, Core core,
                                  bool record_prims, int cores) {
  return estimate_frame_memory(scene, options, scene_size(scene), core, record_prims, cores);
}

FrameMemory estimate_frame_memory(const Scene& scene, const RenderOptions& options,
                                  const SceneSize& size, Core core, bool record_prims, int cores) {
  const std::uint64_t triangles = size.triangles, vertices = size.vertices;
  const std::uint64_t pixels = std::uint64_t(scene.image.width) * scene.image.height;
  const std::uint64_t samples = pixels * std::uint64_t(options.spp);
  const int threads = resolve_threads(options.threads);
  FrameMemory m;
  // The scene's mesh (indices, polygon ids, positions) and the prepared, camera-relative copy
  // (indices, shading corners, materials, colours or normals).
  m.geometry = 64 * triangles + 48 * vertices;
  m.textures = size.texture_bytes;
  const CoreSize z{triangles, vertices};
  m.core = core_row(core).bytes(scene, z);
  if (cores > 1) {  // compare: at least every triangle core's at once (its defaults)
    std::uint64_t triangle_cores = 0;
    for (const CoreRow* row : core_rows())
      if (row->sees_triangles) triangle_cores += row->bytes(scene, z);
    m.core = std::max(m.core, triangle_cores);
  }
  // The linear float framebuffer, the 8-bit (or float) copy being encoded and the encoded file.
  m.image = std::uint64_t(cores) * 12 * pixels + 6 * pixels;
  const std::uint64_t tile = 32 * 32 * std::uint64_t(options.spp);
  m.samples = std::uint64_t(threads) * tile * (4 * (4 + 3));
  if (record_prims) m.prims = std::uint64_t(cores) * samples * sizeof(std::uint32_t);
  // The shadow maps of a core that makes them (compare's second core is the scanline core
  // unless named).
  if (core_row(core).shadow_maps || cores > 1)
    m.shadow_maps = scene_shadow_map_bytes(scene, options.shadow_map, triangles);
  return m;
}

std::string FrameMemory::describe() const {
  std::string parts;
  const auto part = [&](const char* what, std::uint64_t bytes) {
    if (bytes == 0) return;
    parts += fmt::format("{}{} {}", parts.empty() ? "" : ", ", what, human_bytes(double(bytes)));
  };
  part("geometry", geometry);
  part("core", core);
  part("textures", textures);
  part("image", image);
  part("samples", samples);
  part("prims", prims);
  part("shadow maps", shadow_maps);
  return fmt::format("{} ({})", human_bytes(double(total())), parts);
}

void check_frame_memory(const FrameMemory& estimate) {
  const std::uint64_t available = available_memory();
  if (estimate.total() > available)
    throw RunError(fmt::format("this frame needs an estimated {}; {} of memory is available",
                               estimate.describe(), human_bytes(double(available))));
}

void set_frame_times(Frame& f, std::vector<double> times) {
  f.frames = int(times.size());
  f.render_first_seconds = times.front();
  if (times.size() > 1) times.erase(times.begin());
  f.render_min_seconds = *std::min_element(times.begin(), times.end());
  f.render_seconds = median(times);
}

Frame render_frame(const PreparedScene& ps, const FrameOptions& options) {
  Frame f;
  const int w = ps.camera.width, h = ps.camera.height;
  const int repeat = std::max(1, options.repeat);
  FrameRenderer renderer(ps, options, false);
  f.threads = renderer.threads();
  f.build_seconds = renderer.build_seconds();
  f.setup_seconds = renderer.setup_seconds();
  // A core that sees surfaces, not triangles (the reference): no visibility to compare.
  const bool record = options.keep_prims && core_row(options.core).sees_triangles;
  if (record) f.prims.assign(std::size_t(w) * h * ps.spp, kMiss);
  Progress progress(name_of(options.core),
                    tile_count(w, h, renderer.tile_size()) * std::size_t(repeat), options.progress,
                    options.watch);
  if (options.keep_shadows && ps.lighting.shadow_lights > 0) {
    f.shadows.assign(std::size_t(w) * h * ps.spp * std::size_t(ps.lighting.shadow_lights), -1.f);
    renderer.record_shadows(f.shadows.data());
  }
  std::vector<double> times;
  for (int i = 0; i < repeat; ++i)
    times.push_back(renderer.render(progress, record ? f.prims.data() : nullptr));
  set_frame_times(f, times);
  f.image = renderer.take_image();
  return f;
}

PreparedScene prepare_for(Core core, Scene& scene, const RenderOptions& options) {
  return core_row(core).reads_scene ? prepare(scene, options) : prepare_and_release(scene, options);
}

Image resolve_film(const SampleFilm& film, int threads) {
  const int ts = film.tile_size;
  FrameBuffers buffers;
  buffers.reserve(film.width, film.height, std::size_t(ts) * ts * film.spp, threads);
  for_each_tile(film.width, film.height, ts, threads, [&](const Tile& tile, int thread) {
    TileColours colours = buffers.scratch[std::size_t(thread)].colours();
    const DepthSample* in = film.samples.data() + film.first(tile);
    const std::size_t n = tile.pixels() * std::size_t(film.spp);
    for (std::size_t i = 0; i < n; ++i)
      colours.r[i] = in[i].r, colours.g[i] = in[i].g, colours.b[i] = in[i].b;
    resolve_tile(tile, film.spp, colours, buffers.image);
  });
  return std::move(buffers.image);
}

std::unique_ptr<TileKernel> make_kernel(const PreparedScene& ps, const FrameOptions& options) {
  CoreOptions o;
  o.threads = options.threads;
  o.interp = options.interp;
  o.bvh = options.bvh;
  o.rays = double(ps.camera.width) * ps.camera.height * ps.spp *
           (options.expected_frames > 0 ? options.expected_frames : std::max(1, options.repeat));
  o.progress = options.progress;
  o.movable = options.movable;
  o.scene = options.scene;
  return make_kernel(options.core, ps, o);
}

FrameRenderer::FrameRenderer(const PreparedScene& ps, const FrameOptions& options, bool warm_up)
    : ps_(ps), threads_(resolve_threads(options.threads)), share_(options.share) {
  const Stopwatch build;
  kernel_ = make_kernel(ps, options);
  build_seconds_ = build.seconds();
  setup(warm_up);
}

FrameRenderer::FrameRenderer(const PreparedScene& ps, std::shared_ptr<TileKernel> kernel,
                             int threads, bool warm_up)
    : ps_(ps), kernel_(std::move(kernel)), threads_(resolve_threads(threads)) {
  setup(warm_up);
}

void FrameRenderer::setup(bool warm_up) {
  const Stopwatch setup;
  reserve_buffers();
  setup_seconds_ = setup.seconds();
  if (warm_up) render();  // caches and the core's own per-frame buffers
}

FrameRenderer::~FrameRenderer() = default;

void FrameRenderer::reserve_buffers() {
  const int ts = kernel_->tile_size();
  buffers_.reserve(ps_.camera.width, ps_.camera.height, std::size_t(ts) * ts * ps_.spp, threads_,
                   kernel_->surface_hits(), ps_.lighting.shadow_lights);
}

double FrameRenderer::render(Progress& progress, std::uint32_t* prims) {
  const Stopwatch clock;
  const PreparedScene& ps = ps_;
  const int w = ps.camera.width, h = ps.camera.height, ts = kernel_->tile_size();
  reserve_buffers();  // sized already unless the camera or the samples changed since last frame
  SampleFilm* film = share_.film;
  if (film) film->reset(w, h, ts, ps.spp);
  kernel_->begin_frame(threads_);
  const double begun = clock.seconds();
  const TileKernel& kernel = *kernel_;
  Image& image = buffers_.image;
  // Per thread, when timed: seconds in trace, shade and resolve (a cache line each).
  struct alignas(64) Spent {
    double trace = 0, shadow = 0, shade = 0, resolve = 0;
  };
  std::vector<Spent> spent(time_stages_ ? std::size_t(threads_) : 0);
  const auto stage = [&](double Spent::*field, int thread, auto&& run) {
    if (spent.empty()) return run();
    const Stopwatch s;
    run();
    spent[std::size_t(thread)].*field += s.seconds();
  };
  const std::size_t parts = std::size_t(share_.parts), part = std::size_t(share_.part);
  for_each_tile(w, h, ts, threads_, [&](const Tile& tile, int thread) {
    if (parts > 1 && tile_index(tile, w, ts) % parts != part) {
      for (int y = tile.y0; y < tile.y1; ++y)  // another process's tile
        std::fill(image.pixels.begin() + std::ptrdiff_t(y) * w + tile.x0,
                  image.pixels.begin() + std::ptrdiff_t(y) * w + tile.x1, glm::vec3(0.f));
      progress.tick();
      return;
    }
    SampleBuffer& scratch = buffers_.scratch[std::size_t(thread)];
    TileHits hits = scratch.hits();
    TileColours colours = scratch.colours();
    stage(&Spent::trace, thread, [&] {
      kernel.trace_tile(tile, hits);
      if (prims) record_prims(tile, w, ps.spp, hits, prims);
    });
    if (hits.shadow)
      stage(&Spent::shadow, thread, [&] {
        // The lanes past the tile's samples are misses (as shade_samples makes them).
        const std::size_t n = tile.pixels() * std::size_t(ps.spp);
        std::fill(hits.prim + n, hits.prim + round_up_to_lanes(n), kMiss);
        kernel.shadow_tile(tile, hits);
        if (shadows_out_) record_shadows_of(tile, hits);
      });
    stage(&Spent::shade, thread, [&] { shade_samples(ps, tile, hits, colours); });
    if (film) film->keep(tile, hits, colours);
    stage(&Spent::resolve, thread, [&] { resolve_tile(tile, ps.spp, colours, image); });
    progress.tick();
  });
  progress.done();
  kernel_->finish_frame();
  if (!spent.empty()) {
    stages_ = {begun, 0, 0, 0, 0};
    for (const Spent& t : spent) {
      stages_.trace += t.trace / threads_;
      stages_.shadow += t.shadow / threads_;
      stages_.shade += t.shade / threads_;
      stages_.resolve += t.resolve / threads_;
    }
  }
  return clock.seconds();
}

void FrameRenderer::record_shadows_of(const Tile& tile, const TileHits& hits) const {
  const int w = ps_.camera.width, spp = ps_.spp;
  const std::size_t all = std::size_t(w) * std::size_t(ps_.camera.height) * std::size_t(spp);
  for (int l = 0; l < ps_.lighting.shadow_lights; ++l) {
    const float* visible = hits.visibility(l);
    float* out = shadows_out_ + std::size_t(l) * all;
    for (int s = 0; s < spp; ++s)
      for (int y = tile.y0; y < tile.y1; ++y)
        for (int x = tile.x0; x < tile.x1; ++x) {
          const std::size_t i = tile_sample_index(tile, x, y, s);
          out[image_sample_index(w, spp, x, y, s)] = hits.prim[i] == kMiss ? -1.f : visible[i];
        }
  }
}

double FrameRenderer::render(std::uint32_t* prims) {
  Progress quiet("", 1, false);
  return render(quiet, prims);
}

}  // namespace shadelab
