// embree_still STACKS SLICES WIDTH HEIGHT: the time-to-image baseline — a minimal Embree program,
// written from Embree's manual and sharing no code with shadelab, that builds a UV sphere of
// 2·(STACKS−1)·SLICES triangles (Embree's default build: a static scene, MEDIUM quality) and
// traces one WIDTH×HEIGHT frame of primary rays from (0, 0, 3) towards the origin with
// rtcIntersect1, one OpenMP thread per core. Prints {"generate_s", "build_s", "trace_s", "hits"}
// as JSON: build_s counts the device, Embree's buffers filled from the mesh and rtcCommitScene;
// generate_s (the sphere's arrays) is apart, as a user's mesh would come from elsewhere.
#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: embree_still STACKS SLICES WIDTH HEIGHT\n");
    return 2;
  }
  const int stacks = std::atoi(argv[1]), slices = std::atoi(argv[2]);
  const int width = std::atoi(argv[3]), height = std::atoi(argv[4]);
  const double pi = 3.14159265358979323846;

  // The sphere, as a user's mesh arrives (from a file, a generator): poles, then rings; a fan
  // at each pole and two triangles a quad between rings.
  const double t0 = now();
  const std::size_t vertices = std::size_t(stacks - 1) * slices + 2;
  const std::size_t triangles = 2 * std::size_t(stacks - 1) * slices;
  std::vector<float> v(3 * vertices);
  std::vector<unsigned> t(3 * triangles);
  const auto put = [&](std::size_t k, double theta, double phi) {
    v[3 * k] = float(std::sin(theta) * std::cos(phi));
    v[3 * k + 1] = float(std::cos(theta));
    v[3 * k + 2] = float(-std::sin(theta) * std::sin(phi));
  };
  put(0, 0, 0);
  put(vertices - 1, pi, 0);
  for (int i = 1; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) put(1 + std::size_t(i - 1) * slices + j, pi * i / stacks,
                                         2 * pi * j / slices);
  const auto ring = [&](int i, int j) { return unsigned(1 + (i - 1) * slices + j % slices); };
  std::size_t n = 0;
  const auto tri = [&](unsigned a, unsigned b, unsigned c) {
    t[3 * n] = a, t[3 * n + 1] = b, t[3 * n + 2] = c, ++n;
  };
  for (int j = 0; j < slices; ++j) tri(0, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      tri(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      tri(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < slices; ++j)
    tri(unsigned(vertices - 1), ring(stacks - 1, j + 1), ring(stacks - 1, j));

  // The manual's way: a device, a scene, a triangle geometry with Embree's own buffers filled
  // from the mesh, committed.
  const double t1 = now();
  // SHADELAB_EMBREE_CONFIG, as shadelab reads it, so that both run the same kernels.
  RTCDevice device = rtcNewDevice(std::getenv("SHADELAB_EMBREE_CONFIG"));
  RTCScene scene = rtcNewScene(device);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  std::memcpy(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                      3 * sizeof(float), vertices),
              v.data(), v.size() * sizeof(float));
  std::memcpy(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                      3 * sizeof(unsigned), triangles),
              t.data(), t.size() * sizeof(unsigned));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  const double t3 = now();

  // Primary rays through pixel centres, a 45° vertical field of view.
  const float tan_half = std::tan(float(pi) / 8.f), aspect = float(width) / float(height);
  std::vector<unsigned> prim(std::size_t(width) * height);
  long hits = 0;
#pragma omp parallel for schedule(dynamic, 4) reduction(+ : hits)
  for (int y = 0; y < height; ++y) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int x = 0; x < width; ++x) {
      RTCRayHit rh{};
      rh.ray.org_z = 3.f;
      rh.ray.dir_x = (2.f * (x + 0.5f) / width - 1.f) * tan_half * aspect;
      rh.ray.dir_y = (1.f - 2.f * (y + 0.5f) / height) * tan_half;
      rh.ray.dir_z = -1.f;
      rh.ray.tnear = 0.f;
      rh.ray.tfar = INFINITY;
      rh.ray.mask = ~0u;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &context, &rh);
      prim[std::size_t(y) * width + x] = rh.hit.primID;
      hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
  }
  const double t4 = now();
  std::printf("{\"generate_s\": %.6f, \"build_s\": %.6f, \"trace_s\": %.6f, \"hits\": %ld}\n",
              t1 - t0, t3 - t1, t4 - t3, hits);
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return 0;
}
