#include <gtest/gtest.h>

#include <cmath>

#include "shadelab/camera.h"
#include "shadelab/error.h"

namespace shadelab {
namespace {

double angle_between(glm::dvec3 a, glm::dvec3 b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

TEST(Camera, CentreRayIsTheViewDirection) {
  CameraDesc d{{1, 2, 3}, {-2, 0.5, -1}, {0, 1, 0}, 50, 0};
  const CameraFrame f = make_camera_frame(d, 640, 480, 0.01);
  const glm::dvec3 view = glm::normalize(d.look_at - d.eye);
  const glm::dvec3 centre = glm::normalize(glm::dvec3(f.ray_direction(320, 240)));
  EXPECT_LT(angle_between(centre, view), 1e-6);
}

TEST(Camera, EdgeRaysMakeHalfTheFieldOfView) {
  CameraDesc d{{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 40, 0};
  const CameraFrame f = make_camera_frame(d, 300, 200, 0.01);
  const glm::dvec3 fwd(f.forward);
  const double half = 20.0 * M_PI / 180.0;
  EXPECT_NEAR(angle_between(glm::dvec3(f.ray_direction(150, 0)), fwd), half, 1e-6);    // top edge
  EXPECT_NEAR(angle_between(glm::dvec3(f.ray_direction(150, 200)), fwd), half, 1e-6);  // bottom
  // Horizontally the half-angle is atan(aspect · tan(fov/2)).
  EXPECT_NEAR(angle_between(glm::dvec3(f.ray_direction(0, 100)), fwd),
              std::atan(1.5 * std::tan(half)), 1e-6);
  // Row 0 is at the top: the ray through it leans up.
  EXPECT_GT(f.ray_direction(150, 0).y, 0.f);
  EXPECT_LT(f.ray_direction(0, 100).x, 0.f);
}

TEST(Camera, RayParameterIsViewDepth) {
  CameraDesc d{{0, 0, 0}, {1, 1, 1}, {0, 1, 0}, 70, 0};
  const CameraFrame f = make_camera_frame(d, 64, 64, 0.01);
  for (float px : {0.f, 10.5f, 63.f})
    EXPECT_NEAR(glm::dot(f.ray_direction(px, 17.25f), f.forward), 1.0, 1e-6);
}

TEST(Camera, DegenerateCamerasAreRefused) {
  EXPECT_THROW(make_camera_frame({{0, 0, 0}, {0, 0, 0}, {0, 1, 0}, 40, 0}, 8, 8, 0.1), InputError);
  EXPECT_THROW(make_camera_frame({{0, 0, 0}, {0, 0, -1}, {0, 0, 0}, 40, 0}, 8, 8, 0.1), InputError);
  EXPECT_THROW(make_camera_frame({{0, 0, 0}, {0, 1, 0}, {0, 2, 0}, 40, 0}, 8, 8, 0.1), InputError);
  EXPECT_THROW(make_camera_frame({{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 180, 0}, 8, 8, 0.1),
               InputError);
  EXPECT_THROW(make_camera_frame({{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 0, 0}, 8, 8, 0.1), InputError);
}

}  // namespace
}  // namespace shadelab
