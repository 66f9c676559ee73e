#include "shadelab/camera.h"

#include <cmath>
#include <string>

#include "shadelab/error.h"

namespace shadelab {

namespace {
// Below this |sin| between up and the view direction the image's roll is undefined.
constexpr double kMinUpSine = 1e-9;
}  // namespace

CameraProblem camera_problem(const CameraDesc& c) {
  const glm::dvec3 view = c.look_at - c.eye;
  if (!(glm::length(view) > 0.0)) return {"look_at", "eye and look_at must differ"};
  if (!(glm::length(c.up) > 0.0)) return {"up", "up must not be zero"};
  if (!(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0))
    return {"fov_y", "fov_y must lie in (0, 180) degrees"};
  const double sine = glm::length(glm::cross(glm::normalize(view), glm::normalize(c.up)));
  if (!(sine > kMinUpSine)) return {"up", "up must not be parallel to the view direction"};
  return {};
}

CameraFrame make_camera_frame(const CameraDesc& c, int width, int height, double near) {
  if (const CameraProblem p = camera_problem(c); p.what)
    throw InputError(std::string("camera: ") + p.what);
  const glm::dvec3 f = glm::normalize(c.look_at - c.eye);
  const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
  const glm::dvec3 u = glm::cross(r, f);
  CameraFrame frame;
  frame.forward = glm::vec3(f);
  frame.right = glm::vec3(r);
  frame.up = glm::vec3(u);
  frame.tan_half_fov = float(std::tan(c.fov_y_deg * 3.14159265358979323846 / 360.0));
  frame.width = width;
  frame.height = height;
  frame.aspect = float(width) / float(height);
  frame.near = float(near);
  return frame;
}

}  // namespace shadelab
