// The pinhole camera. Geometry reaches the cores camera-relative (the eye at the origin), so the
// frame every core uses has no position: only its axes, its field of view and its image size.
#pragma once

#include <cmath>

#include <glm/glm.hpp>

namespace shadelab {

struct CameraDesc {
  glm::dvec3 eye{0.0, 1.0, 5.0};
  glm::dvec3 look_at{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_deg = 40.0;  // vertical, in (0, 180)
  double near = 0.0;        // view depth below which geometry is ignored; 0: chosen from the scene
  bool fit = false;         // [camera] fit: eye and look_at moved to frame the scene (fit_camera)
  // A fitted camera that orbits: the direction from the scene's centre to the eye is given by
  // azimuth (about `up`, from the front towards the right) and elevation (above the plane
  // across `up`), in degrees, not by eye − look_at. NaN: the model view's, the eye along
  // 0.4 right + 0.3 up + 1 front (front: +z for up ±y or ±x, −y for up +z, +y for up −z).
  bool orbit = false;
  double azimuth_deg = NAN, elevation_deg = NAN;
};

// Why a camera cannot be built ({nullptr, nullptr} when it can), and the key it is about, so
// that the scene parser can put the message at the right place.
struct CameraProblem {
  const char* key = nullptr;
  const char* what = nullptr;
};
CameraProblem camera_problem(const CameraDesc& c);

struct CameraFrame {
  glm::vec3 forward{0, 0, -1}, right{1, 0, 0}, up{0, 1, 0};  // orthonormal, right-handed
  float tan_half_fov = 0.f;                                  // tan(fov_y / 2)
  float aspect = 1.f;                                        // width / height
  int width = 0, height = 0;
  float near = 0.f;

  // NDC of image point (px, py): x = 2·px/W − 1, y = 1 − 2·py/H (row 0 at the top).
  glm::vec2 ndc(float px, float py) const {
    return {2.f * px / float(width) - 1.f, 1.f - 2.f * py / float(height)};
  }
  // The direction through image point (px, py), scaled so that dot(dir, forward) = 1: a ray's
  // parameter t is then the view depth of what it hits, the quantity the cores compare.
  glm::vec3 ray_direction(float px, float py) const {
    const glm::vec2 n = ndc(px, py);
    return forward + right * (n.x * tan_half_fov * aspect) + up * (n.y * tan_half_fov);
  }
  // The inverse: the image point camera-relative point P projects to, and its view depth.
  glm::vec2 image_point(const glm::vec3& P) const {
    const float depth = glm::dot(P, forward);
    const float nx = glm::dot(P, right) / (depth * tan_half_fov * aspect),
                ny = glm::dot(P, up) / (depth * tan_half_fov);
    return {(nx + 1.f) * 0.5f * float(width), (1.f - ny) * 0.5f * float(height)};
  }
};

// The rays through image points in the one form the ray-cast core and the shading core share:
// d(px, py) = forward + right·u(px) + up·v(py), u = px·sx − ax, v = ay − py·sy — the same as
// CameraFrame::ray_direction, with the divisions taken out: dot(d, forward) = 1.
struct RayGrid {
  glm::vec3 forward, right, up;
  float sx, sy, ax, ay;
  explicit RayGrid(const CameraFrame& c)
      : forward(c.forward),
        right(c.right),
        up(c.up),
        sx(2.f * c.tan_half_fov * c.aspect / float(c.width)),
        sy(2.f * c.tan_half_fov / float(c.height)),
        ax(c.tan_half_fov * c.aspect),
        ay(c.tan_half_fov) {}
  float u(float px) const { return px * sx - ax; }
  float v(float py) const { return ay - py * sy; }
};

// Throws InputError when camera_problem() finds one.
CameraFrame make_camera_frame(const CameraDesc& c, int width, int height, double near);

}  // namespace shadelab
