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
  if (options.record_prims) f.prims.assign(std::size_t(w) * h * ps.spp, Hit::kMiss);
  std::uint32_t* prims = options.record_prims ? f.prims.data() : nullptr;
  if (options.core == Core::Raycast) {
    Stopwatch build;
    const RaycastCore core(ps);
    f.build_seconds = build.seconds();
    Progress progress("raycast", tile_count(w, h, RaycastCore::kTileSize), options.progress);
    Stopwatch frame;
    core.render(f.threads, progress, f.image, prims);
    f.render_seconds = frame.seconds();
  } else if (options.core == Core::Reference) {
    if (!options.scene) throw RunError("the reference core needs the scene");
    Stopwatch build;
    const ReferenceCore core(*options.scene, ps);
    f.build_seconds = build.seconds();
    Progress progress("reference", tile_count(w, h, 16), options.progress);
    Stopwatch frame;
    f.image = core.render(ps.spp, f.threads, progress);
    f.render_seconds = frame.seconds();
    if (options.record_prims) f.prims.clear();
  } else {
    ScanlineCore core(ps, ScanlineOptions{options.interp == Interp::Screen});
    Progress progress("scanline", tile_count(w, h, ScanlineCore::kTileSize), options.progress);
    Stopwatch frame;
    core.render(f.threads, progress, f.image, prims);
    f.render_seconds = frame.seconds();
  }
  return f;
}

struct FrameRenderer::Cores {
  std::unique_ptr<RaycastCore> raycast;
  std::unique_ptr<ScanlineCore> scanline;
};

FrameRenderer::FrameRenderer(const PreparedScene& ps, const FrameOptions& options)
    : cores_(std::make_unique<Cores>()), threads_(resolve_threads(options.threads)) {
  if (options.core == Core::Raycast)
    cores_->raycast = std::make_unique<RaycastCore>(ps);
  else if (options.core == Core::Scanline)
    cores_->scanline =
        std::make_unique<ScanlineCore>(ps, ScanlineOptions{options.interp == Interp::Screen});
  else
    throw RunError("FrameRenderer: the reference core renders through ReferenceCore");
  render();  // the warm-up frame: caches, thread pools and the framebuffer's pages
}

FrameRenderer::~FrameRenderer() = default;

double FrameRenderer::render(std::uint32_t* prims) {
  Progress quiet("", 1, false);
  const Stopwatch clock;
  if (cores_->raycast)
    cores_->raycast->render(threads_, quiet, image_, prims);
  else
    cores_->scanline->render(threads_, quiet, image_, prims);
  return clock.seconds();
}

}  // namespace shadelab
