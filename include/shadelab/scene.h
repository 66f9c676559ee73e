// The scene as a user describes it (TOML, docs/scene-format.md), loaded and validated.
// Geometry is kept in object space with its transform; prepare() makes it camera-relative.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/camera.h"
#include "shadelab/material.h"
#include "shadelab/mesh.h"
#include "shadelab/options.h"
#include "shadelab/shapes.h"
#include "shadelab/transform.h"

namespace shadelab {

struct ImageSettings {
  int width = 1280, height = 720;
  glm::vec3 background{0.f};
};

struct LightDesc {
  bool directional = false;
  glm::dvec3 position{0.0, 5.0, 5.0};
  glm::dvec3 direction{0.0, -1.0, 0.0};  // the direction the light travels
  glm::vec3 intensity{1.f};
  glm::vec3 attenuation{1.f, 0.f, 0.f};
  bool shadows = false;  // casts shadows: its diffuse and specular terms reach only what it sees
};

// Sets the resolution of the object's analytic shape (set_resolution, shapes.h) and regenerates
// its mesh; a mesh file, terrain or cube is left as it is.
void retessellate(struct Object& object, int t);


struct Object {
  std::string label;  // "objects[0] (models/bunny.off)", for messages and `info`
  std::string where;  // "scene.toml:12:1", its table in the scene file (a model file: the file)
  AnalyticShape shape;
  Mesh mesh;  // object space
  TransformDesc transform;
  int material = -1;  // into Scene::materials; -1: the mesh's own, else the default
  NormalSource normals = NormalSource::Average;
  std::string normals_why;  // why normals = "auto" chose them (info prints it); else empty
  double crease_deg = 180.0;
  // `morph_to`: the positions the mesh's vertices move to over the animation (the same vertex
  // count and triangles as `mesh`, checked when the scene is read); empty: no morph.
  std::vector<glm::vec3> morph_to;
  Ease ease = Ease::Linear;
  // The ground a model file is put on (--ground): placed under the other objects' bounds by
  // frame_scene, and not framed.
  bool ground = false;
  // The triangles it has; for an object whose geometry was not loaded, a shape's exact count or
  // a mesh file's estimate (estimate_mesh_triangles).
  double triangles = 0;
};

// A key of the camera's path: at `frame`, the eye and/or the point looked at.
struct CameraKey {
  int frame = 0;
  bool has_eye = false, has_look_at = false;
  glm::dvec3 eye{0.0}, look_at{0.0};
};

// [animation]: frames 0 … frames − 1, the morphs' t = i / (frames − 1), and the camera's keys.
struct Animation {
  int frames = 1;
  double fps = 24.0;
  std::vector<CameraKey> camera_keys;  // in frame order
};

struct Scene {
  std::string name;  // the file, or "<default scene>"
  glm::vec3 ambient{0.1f};
  CameraDesc camera;
  ImageSettings image;
  std::vector<std::string> material_names;
  std::vector<Material> materials;
  std::vector<LightDesc> lights;
  std::vector<Object> objects;
  Animation animation;
  bool light_rig = false;  // a model file's two lights, placed round the fitted eye (frame_scene)
  double light_rig_exposure = 1.0;  // where they were placed, rig_exposure's metering of them
  // What was read but cannot be used as the file asks (an embedded image that is empty): each
  // one line naming its file, printed by the CLI as a warning; the render goes on without it.
  std::vector<std::string> warnings;

  std::size_t triangle_count() const;
  bool animated() const;  // more than one frame
  bool casts_shadows() const;  // a light has shadows = true
};

// What a scene file says: the scene, and the renderer's options its [render] table sets. Kept
// apart: the same scene renders under any options, and a front end's flags or keywords override
// the file's (app/overrides.h) without touching the scene.
struct SceneFile {
  Scene scene;
  RenderOptions render;
};

constexpr int kMaxImageSide = 16384;
constexpr int kMaxSpp = 256;
// Why an spp value is refused, or nullptr.
const char* spp_problem(long long spp);
// Why a colour (a material's ka, kd or ks, a light's intensity, the ambient light, the
// background) is refused, or nullptr: each channel finite, ≥ 0 and at most a float's largest,
// 3.4·10³⁸ (the scene reader, the CLI's --background and the Python module's setters).
const char* colour_problem(const glm::dvec3& rgb);
// Why a material's specular exponent ns is refused, or nullptr: it must lie in [0, 10⁶].
const char* ns_problem(double ns);
// Why a position, a translation or a rotation is refused, or nullptr: each coordinate finite.
const char* finite_problem(const glm::dvec3& v);
// Why a direction, an up vector or a scale is refused, or nullptr: finite, and (a direction, an
// up vector) not zero or (a scale) no coordinate zero.
const char* direction_problem(const glm::dvec3& v);
const char* scale_problem(const glm::dvec3& v);

// Reads and validates a scene file; mesh paths are relative to it. Throws InputError with
// "file:line:column: what" on any defect.
SceneFile load_scene(const std::filesystem::path& path);
// What a scene may ask for beyond its files: the shapes it generates, together (the fuzz
// targets lower it).
struct SceneLimits {
  double max_generated_triangles = 64.0 * 1024 * 1024;
  // Which objects get their geometry, loaded or generated (null: all). The others keep their
  // settings and an empty mesh, and nothing that needs their mesh is checked (render
  // --distribute objects: each process loads its share of the objects).
  std::function<bool(std::size_t object)> load_geometry;
};
// The same from text; `name` is used in messages, `base` resolves mesh paths.
SceneFile parse_scene(const std::string& text, const std::string& name,
                  const std::filesystem::path& base, const SceneLimits& limits = {});
// The same, read under `limits`.
SceneFile load_scene(const std::filesystem::path& path, const SceneLimits& limits);
// A box in world space (empty: lo > hi).
struct WorldBounds {
  glm::dvec3 lo{HUGE_VAL}, hi{-HUGE_VAL};
  WorldBounds& add(const WorldBounds& b) {
    return lo = glm::min(lo, b.lo), hi = glm::max(hi, b.hi), *this;
  }
  bool is_empty() const { return !(lo.x <= hi.x); }
};
// The world-space box of an object's mesh (empty without vertices).
WorldBounds world_bounds(const Object& object);
WorldBounds world_bounds(const Scene& scene);  // of all its objects

// Frames the scene at its image size: a fitted camera (camera.fit, camera.orbit) moved so that
// the sphere round its objects' bounds fits the narrower field of view with a margin, and a
// model's light rig (Scene::light_rig) placed round the eye. Every size and view option is
// applied first.
void frame_scene(Scene& scene);
// A ground for a fitted camera's objects (--ground): a plane that frame_scene places under
// their box, across the camera's up, and does not frame. Once: a scene with one keeps it.
void add_ground(Scene& scene);
// The camera part: look_at becomes the centre of the sphere around the objects' world-space
// bounding box, and the eye moves along its direction from look_at (eye − look_at, or the
// orbit's angles) to the distance at which a sphere kFitMargin times as large just fits the
// narrower of the two fields of view: the objects keep off the image's edges (a box's corner
// lies on the sphere). Nothing changes for a scene without vertices.
void fit_camera(Scene& scene);
constexpr double kFitMargin = 1.05;

// A model file's look (model_scene): its light rig's key and fill intensities, its ambient light,
// its background (sRGB) and the albedo of the ground --ground puts under it.
constexpr float kKeyLight = 1.1f, kFillLight = 0.14f, kModelAmbient = 0.03f;
// The rig is made for a model of the default material (kd 0.8). A model whose own materials
// are darker on average gets all three raised, as a camera meters its subject — by the square
// root of the ratio, half of it in stops, so that a dark model still looks darker than a light
// one — at most kMaxRigExposure: rig_exposure.
constexpr double kMaxRigExposure = 2.0;
// The rig's exposure for the scene's objects but its ground: √(0.8 / their mean albedo) (each
// triangle's area weighting its material's luminance — a texture's mean texel where it has one,
// else kd), in [1, kMaxRigExposure]; exactly 1 for a model of the default material.
double rig_exposure(const Scene& scene);
constexpr double kModelBackgroundSrgb = 0.2;
constexpr float kGroundAlbedo = 0.3f;
// The ground's fade to the background (a texture prepare makes, where the scene is lit): from
// kGroundFadeFrom of its half-width from its centre to kGroundFadeTo, in kGroundTexture² texels.
constexpr double kGroundFadeFrom = 0.3, kGroundFadeTo = 0.9;
constexpr int kGroundTexture = 128;

// Whether `path` names a mesh file that `model_scene` takes (by its extension: .obj .ply .stl
// .off .gltf .glb).
bool is_model_file(const std::filesystem::path& path);
// A model file as the scene (`shadelab render bunny.obj`): the model as one object with its
// file's materials and normals ("auto"), the default image and render settings, the camera
// looking at it from the front, a little right and above (eye − look_at along (0.4, 0.3, 1)),
// fitted (fit_camera), a light rig (a key light from the upper left, kKeyLight, and a weak fill
// from the right, kFillLight, each at the eye's distance from the centre), ambient kModelAmbient
// and a grey background (kModelBackgroundSrgb). Throws InputError for the file's defects.
Scene model_scene(const std::filesystem::path& path);
// What `shadelab render PATH` renders: a model file's scene (model_scene), a scene file's
// (load_scene: .toml, or a name without an extension), or with an empty path the built-in
// default scene; a model's options are the defaults. Any other extension is refused
// (InputError) before the file is read.
SceneFile load_any_scene(const std::filesystem::path& path);

// The built-in default scene (scenes/default.toml, compiled in).
SceneFile default_scene(const SceneLimits& limits = {});

}  // namespace shadelab
