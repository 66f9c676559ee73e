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

}  // namespace shadelab
