// The ray-cast core's floor: a minimal Embree loop, written from Embree's manual and sharing no
// code with the cores — its own device and BVH, 16-wide packets (8 where Embree has no native
// 16-wide path) of primary rays over square tiles, RTC_SCENE_FLAG_ROBUST, ray directions computed
// in the loop, each pixel's primID stored. What the ray-cast core does beyond this is its cost.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/camera.h"

namespace shadelab::bench {

struct FloorOptions {
  int tile = 8;              // tile side in pixels
  int packet_w = 4;          // a packet's width in pixels; its height 16 / packet_w (or 8 / …)
  bool high_quality = true;  // RTC_BUILD_QUALITY_HIGH, as the core builds below 2^18 triangles
  int threads = 2;
  // primIDs into one image-sized array (the manual's loop), or into each thread's tile (as the
  // core keeps its hits: a tile's worth stays in cache).
  bool image_prims = true;
};

class EmbreeFloor {
 public:
  EmbreeFloor(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles,
              const FloorOptions& options);
  ~EmbreeFloor();
  // One frame of W×H primary rays through `camera` (eye at the origin); returns the number of
  // pixels that hit (so that the work is not optimised away).
  std::size_t frame(const CameraFrame& camera);
  int packet_size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shadelab::bench
