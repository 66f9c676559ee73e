#include "cores/embree_device.h"

#include <cstring>

#include <fmt/format.h>

#include "cores/embree_isa.h"
#include "shadelab/error.h"

namespace shadelab {

EmbreeDevice::EmbreeDevice(int threads) {
  const std::string user = embree_user_config();  // InputError for a bad variable
  isa_ = embree_isa(user);
  const std::string config = embree_device_config(threads, user);
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_)
    throw RunError(
        fmt::format("Embree: cannot create a device (error {})", int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
  rtcSetDeviceMemoryMonitorFunction(device_, &EmbreeDevice::on_memory, this);
}

EmbreeDevice::~EmbreeDevice() {
  rtcReleaseDevice(device_);
}

bool EmbreeDevice::native_ray16() const {
  return rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
}

void EmbreeDevice::on_error(void* user, RTCError code, const char* what) {
  auto* self = static_cast<EmbreeDevice*>(user);
  std::lock_guard<std::mutex> lock(self->error_mutex_);
  if (self->error_.empty())
    self->error_ = fmt::format("Embree error {}: {}", int(code), what ? what : "");
}

bool EmbreeDevice::on_memory(void* user, std::ptrdiff_t delta, bool) {
  auto* self = static_cast<EmbreeDevice*>(user);
  const std::ptrdiff_t now = self->bytes_.fetch_add(delta) + delta;
  std::ptrdiff_t peak = self->peak_bytes_.load();
  while (now > peak && !self->peak_bytes_.compare_exchange_weak(peak, now)) {
  }
  return true;  // never refuse: running out of memory shows as std::bad_alloc, exit 3
}

void EmbreeDevice::throw_if_error() {
  std::lock_guard<std::mutex> lock(error_mutex_);
  if (!error_.empty()) throw RunError(error_);
}

RTCScene new_robust_scene(EmbreeDevice& device, RTCBuildQuality quality, bool compact) {
  RTCScene scene = rtcNewScene(device.get());
  rtcSetSceneFlags(scene, compact ? RTCSceneFlags(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_COMPACT)
                                  : RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, quality);
  return scene;
}

unsigned attach_triangles(EmbreeDevice& device, RTCScene scene, const glm::vec3* positions,
                          std::size_t vertices, const glm::uvec3* triangles, std::size_t count,
                          bool shared, RTCBuildQuality geometry_quality) {
  if (count == 0) return RTC_INVALID_GEOMETRY_ID;
  RTCGeometry g = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(g, geometry_quality);
  if (shared) {
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, positions, 0,
                               sizeof(glm::vec3), vertices);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, triangles, 0,
                               sizeof(glm::uvec3), count);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    device.throw_if_error();
    return id;
  }
  // Embree's own buffers: it pads them so that its 16-byte loads of the last vertex stay inside.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        vertices));
  auto* i = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0,
                                                           RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                           count));
  if (v && i) {
    std::memcpy(v, positions, vertices * sizeof(glm::vec3));
    std::memcpy(i, triangles, count * sizeof(glm::uvec3));
  }
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  device.throw_if_error();  // a failed buffer allocation is reported here, not used
  return id;
}

}  // namespace shadelab
