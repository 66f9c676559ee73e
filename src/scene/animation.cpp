#include "scene/animation.h"

#include <charconv>
#include <cstdio>

#include <fmt/format.h>

#include "shadelab/error.h"

namespace shadelab {

double eased(Ease ease, double t) {
  switch (ease) {
    case Ease::Smoothstep:
      return t * t * (3.0 - 2.0 * t);
    case Ease::Linear:
      break;
  }
  return t;
}

double frame_time(const Scene& scene, int frame) {
  const int n = scene.animation.frames;
  return n > 1 ? double(frame) / double(n - 1) : 0.0;
}

namespace {

// A quantity along its keys: linear between the two around `frame`, held beyond the ends.
template <class Has, class Get>
glm::dvec3 along_keys(const std::vector<CameraKey>& keys, int frame, glm::dvec3 fallback,
                      Has has, Get get) {
  const CameraKey* before = nullptr;
  const CameraKey* after = nullptr;
  for (const CameraKey& k : keys) {
    if (!has(k)) continue;
    if (k.frame <= frame) before = &k;
    if (k.frame >= frame && !after) after = &k;
  }
  if (!before && !after) return fallback;
  if (!before) return get(*after);
  if (!after || after->frame == before->frame) return get(*before);
  const double u = double(frame - before->frame) / double(after->frame - before->frame);
  return (1.0 - u) * get(*before) + u * get(*after);
}

}  // namespace

CameraDesc camera_at(const Scene& scene, int frame) {
  CameraDesc c = scene.camera;
  const auto& keys = scene.animation.camera_keys;
  c.eye = along_keys(
      keys, frame, c.eye, [](const CameraKey& k) { return k.has_eye; },
      [](const CameraKey& k) { return k.eye; });
  c.look_at = along_keys(
      keys, frame, c.look_at, [](const CameraKey& k) { return k.has_look_at; },
      [](const CameraKey& k) { return k.look_at; });
  return c;
}

Scene scene_at_frame(const Scene& scene, int frame) {
  Scene s;
  s.name = scene.name;
  s.ambient = scene.ambient;
  s.camera = camera_at(scene, frame);
  s.image = scene.image;
  s.material_names = scene.material_names;
  s.materials = scene.materials;
  s.lights = scene.lights;
  const double t = frame_time(scene, frame);
  s.objects.reserve(scene.objects.size());
  for (const Object& o : scene.objects) {
    Object f;
    f.label = o.label;
    f.shape = o.shape;
    f.transform = o.transform;
    f.material = o.material;
    f.normals = o.normals;
    f.crease_deg = o.crease_deg;
    f.mesh = o.mesh;
    if (!o.morph_to.empty()) {
      f.shape.kind = AnalyticShape::Kind::None;  // a blend has no true surface of its own
      const float a = float(eased(o.ease, t));
      const float b = 1.f - a;
      // At s = 0 and s = 1 the blend is exactly the first or the last mesh.
      for (std::size_t i = 0; i < f.mesh.positions.size(); ++i)
        f.mesh.positions[i] = b * o.mesh.positions[i] + a * o.morph_to[i];
    }
    s.objects.push_back(std::move(f));
  }
  return s;
}

namespace {

// "the scene has frames 0 to 47", or for a still, that it has frame 0 alone.
std::string frames_it_has(int frames) {
  return frames > 1 ? fmt::format("the scene has frames 0 to {}", frames - 1)
                    : std::string("the scene is a still: its one frame is 0 (an animation has "
                                  "[animation] frames = N)");
}

}  // namespace

Scene still_of(const Scene& scene, const std::optional<int>& frame) {
  if (!frame) return scene.animated() ? scene_at_frame(scene, 0) : scene;
  if (*frame < 0 || *frame >= scene.animation.frames)
    throw InputError(fmt::format("--frame {}: {}", *frame, frames_it_has(scene.animation.frames)));
  return scene_at_frame(scene, *frame);
}

FrameRange parse_frame_range(const std::string& text, int frames) {
  const auto fail = [&](const std::string& why) -> FrameRange {
    throw InputError(fmt::format("--frames {}: {}", text, why));
  };
  const auto number = [&](std::string_view part, int& out) {
    const auto r = std::from_chars(part.data(), part.data() + part.size(), out);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size())
      fail("expected FIRST:LAST or FRAME (frame numbers from 0)");
  };
  FrameRange range;
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) {
    number(text, range.first);
    range.last = range.first;
  } else {
    number(std::string_view(text).substr(0, colon), range.first);
    number(std::string_view(text).substr(colon + 1), range.last);
  }
  if (range.first < 0 || range.last >= frames)
    fail(frames_it_has(frames));
  if (range.last < range.first) fail("the last frame comes before the first");
  return range;
}

namespace {

// Where the frame field is and how wide: {-1} when there is none.
struct Field {
  std::size_t at = std::string::npos, length = 0;
  int width = 0;
};

Field find_field(const std::string& pattern, const std::string& flag) {
  Field field;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    int width = 0;
    if (j < pattern.size() && pattern[j] == '0') {
      ++j;
      if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') width = pattern[j++] - '0';
    }
    if (j >= pattern.size() || pattern[j] != 'd')
      throw InputError(fmt::format("{} {}: the frame number is %d or %0Nd (N from 1 to 9); "
                                   "write %% for a % sign",
                                   flag, pattern));
    if (field.at != std::string::npos)
      throw InputError(fmt::format("{} {}: one frame-number field only", flag, pattern));
    field = {i, j + 1 - i, width};
    i = j;
  }
  return field;
}

}  // namespace

bool has_frame_field(const std::string& pattern, const std::string& flag) {
  return find_field(pattern, flag).at != std::string::npos;
}

std::string frame_file(const std::string& pattern, int frame) {
  const Field f = find_field(pattern, "-o");
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (i == f.at) {
      out += fmt::format("{:0{}d}", frame, f.width);
      i += f.length - 1;
    } else if (pattern[i] == '%' && i + 1 < pattern.size() && pattern[i + 1] == '%') {
      out += '%';
      ++i;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

}  // namespace shadelab
