#include "shadelab/render.h"

#include "shadelab/error.h"
#include "shadelab/film.h"
#include "shadelab/raycast.h"
#include "shadelab/reference.h"
#include "shadelab/scanline.h"
#include "shadelab/stats.h"

namespace shadelab {

Frame render_frame(const PreparedScene& ps, const FrameOptions& options) {
  Frame f;
  f.threads = resolve_threads(options.threads);
  const int w = ps.camera.width, h = ps.camera.height;
  if (options.core == Core::Reference) {
    if (!options.scene) throw RunError("the reference core needs the scene");
    Stopwatch build;
    const ReferenceCore core(*options.scene, ps);
    f.build_seconds = build.seconds();
    Progress progress("reference", tile_count(w, h, 16), options.progress);
    Stopwatch frame;
    f.image = core.render(ps.spp, f.threads, progress);
    f.render_seconds = frame.seconds();
    return f;  // the reference sees surfaces, not triangles: no prims
  }
  FrameRenderer renderer(ps, options, false);
  f.build_seconds = renderer.build_seconds();
  if (options.record_prims) f.prims.assign(std::size_t(w) * h * ps.spp, Hit::kMiss);
  Progress progress(to_string(options.core), tile_count(w, h, renderer.tile_size()),
                    options.progress);
  f.render_seconds = renderer.render(progress, options.record_prims ? f.prims.data() : nullptr);
  f.image = renderer.take_image();
  return f;
}

struct FrameRenderer::Cores {
  std::unique_ptr<RaycastCore> raycast;
  std::unique_ptr<ScanlineCore> scanline;
};

FrameRenderer::FrameRenderer(const PreparedScene& ps, const FrameOptions& options, bool warm_up)
    : cores_(std::make_unique<Cores>()), threads_(resolve_threads(options.threads)) {
  const Stopwatch build;
  if (options.core == Core::Raycast)
    cores_->raycast = std::make_unique<RaycastCore>(ps);
  else if (options.core == Core::Scanline)
    cores_->scanline =
        std::make_unique<ScanlineCore>(ps, ScanlineOptions{options.interp == Interp::Screen});
  else
    throw RunError("FrameRenderer: the reference core renders through ReferenceCore");
  build_seconds_ = build.seconds();
  if (warm_up) render();  // caches, thread pools and the framebuffer's pages
}

FrameRenderer::~FrameRenderer() = default;

int FrameRenderer::tile_size() const {
  return cores_->raycast ? RaycastCore::kTileSize : ScanlineCore::kTileSize;
}

double FrameRenderer::render(Progress& progress, std::uint32_t* prims) {
  const Stopwatch clock;
  if (cores_->raycast)
    cores_->raycast->render(threads_, progress, image_, prims);
  else
    cores_->scanline->render(threads_, progress, image_, prims);
  return clock.seconds();
}

double FrameRenderer::render(std::uint32_t* prims) {
  Progress quiet("", 1, false);
  return render(quiet, prims);
}

}  // namespace shadelab
