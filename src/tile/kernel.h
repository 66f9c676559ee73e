// The one interface every core implements: it finds what each sample of a tile sees. The frame
// loop (FrameRenderer, src/frame/frame_renderer.h) owns everything else — the tile schedule, the shading call, the
// box filter, progress, the record of what each sample saw, and the timing — so that the cores
// are peers, and no core shades.
#pragma once

#include <cstddef>

#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab {

class TileKernel {
 public:
  virtual ~TileKernel() = default;

  // The tile side the core is built for; trace_tile() takes tiles of at most this many pixels
  // a side.
  virtual int tile_size() const = 0;
  // True when the core gives surface hits (hits.h: point, normal and material).
  virtual bool surface_hits() const { return false; }
  // Per-frame work before any tile, with `threads` threads (the scanline core projects, clips
  // and bins). Throws RunError.
  virtual void begin_frame(int /*threads*/) {}
  // Fills every sample of `tile` in `hits` (tiles.h layout). Called from many threads at once.
  virtual void trace_tile(const Tile& tile, TileHits& hits) const = 0;
  // A scene whose lights cast shadows (Lighting::shadow_lights > 0), after trace_tile: fills
  // hits.visibility(l) for every sample that hit and every shadowing light l — the ray-cast
  // and reference cores by occlusion rays, the scanline core from its shadow maps (made in
  // begin_frame). Called from many threads at once.
  virtual void shadow_tile(const Tile& tile, TileHits& hits) const = 0;
  // After the frame's tiles: throws RunError for an error a tile met (Embree's device errors).
  virtual void finish_frame() {}

  // A sequence's next frame whose triangles are the same and whose positions have been written
  // in place into the prepared scene's array (a morph). A movable core (FrameOptions::movable:
  // the ray-cast core's refittable BVH) brings what it keeps of the positions up to date and
  // returns the seconds it took; a core that is not movable is made anew for each frame instead.
  virtual bool movable() const { return false; }
  virtual double update_positions() { return 0; }
  // The most bytes the core's own structures held (Embree's BVH while it was built); 0 when the
  // core does not count them.
  virtual std::size_t peak_bytes() const { return 0; }
};

}  // namespace shadelab
