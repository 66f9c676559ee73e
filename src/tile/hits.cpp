#include "tile/hits.h"

namespace shadelab {

void SampleBuffer::resize(std::size_t samples, bool surfaces, int shadow_lights) {
  const std::size_t n = round_up_to_lanes(samples) + kLanes;
  prim_.assign(n, kMiss);
  for (AlignedVector<float>* a : {&b1_, &b2_, &depth_, &r_, &g_, &b_}) a->assign(n, 0.f);
  point_.assign(surfaces ? n : 0, glm::vec3(0.f));
  normal_.assign(surfaces ? n : 0, glm::vec3(0.f, 0.f, 1.f));
  material_.assign(surfaces ? n : 0, 0);
  shadow_.assign(std::size_t(shadow_lights) * n, 1.f);
}

TileHits SampleBuffer::hits() {
  TileHits h{prim_.data(), b1_.data(), b2_.data(), depth_.data()};
  if (!point_.empty()) h.point = point_.data(), h.normal = normal_.data(), h.material = material_.data();
  if (!shadow_.empty()) h.shadow = shadow_.data(), h.shadow_stride = prim_.size();
  return h;
}

TileColours SampleBuffer::colours() {
  return {r_.data(), g_.data(), b_.data()};
}

}  // namespace shadelab
