// The Python module `shadelab` (pybind11): load a scene or a model, change it, render it to a
// NumPy array, compare two cores, sweep speed against error, write an image. Every entry is the
// application layer the CLI runs (src/app/): the same overrides, the same frame, the same
// figures, returned as objects — an array is the EXR `shadelab render` writes, bit for bit. The GIL is released while a frame
// renders; Ctrl-C stops it between tiles (set_cancel_check) and raises KeyboardInterrupt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/compare.h"
#include "app/overrides.h"
#include "app/rules.h"
#include "app/still.h"
#include "app/sweep.h"
#include "base/parallel.h"
#include "base/stopwatch.h"
#include "image/output.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/scene.h"
#include "scene/animation.h"
#include "shadelab/names.h"

namespace py = pybind11;

namespace shadelab::python {

namespace {

// A Python Scene: what a file says, its scene and its [render] options (which render's keywords
// override, as the CLI's flags do).
using ScenePtr = std::shared_ptr<SceneFile>;
using Vec3 = std::tuple<double, double, double>;

Vec3 tuple_of(const glm::dvec3& v) { return {v.x, v.y, v.z}; }
Vec3 tuple_of(const glm::vec3& v) { return {v.x, v.y, v.z}; }
glm::dvec3 dvec_of(const Vec3& t) { return {std::get<0>(t), std::get<1>(t), std::get<2>(t)}; }

// A setter's value held to the scene reader's own rule (scene.h): ValueError
// "name=(x, y, z): why" when the rule refuses it.
glm::dvec3 checked(const char* name, const Vec3& t, const char* (*rule)(const glm::dvec3&)) {
  const glm::dvec3 v = dvec_of(t);
  if (const char* why = rule(v))
    throw InputError(fmt::format("{}=({}, {}, {}): {}", name, v.x, v.y, v.z, why));
  return v;
}

// JSON as Python values (null → None, an object → dict in the JSON's order, …).
template <class Json>
py::object to_python(const Json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

py::array_t<float> array_of(const Image& image) {
  py::array_t<float> a({py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(3)});
  std::memcpy(a.mutable_data(), image.pixels.data(), image.pixels.size() * sizeof(glm::vec3));
  return a;
}

Image image_of(const py::array_t<float, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 3 || a.shape(2) != 3) {
    std::string shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += fmt::format("{}{}", i ? ", " : "", a.shape(i));
    throw InputError(fmt::format("an image is an array of shape (H, W, 3), linear RGB, not ({}{})",
                                 shape, a.ndim() == 1 ? "," : ""));
  }
  if (a.shape(0) < 1 || a.shape(1) < 1 || a.shape(0) > kMaxImageSide || a.shape(1) > kMaxImageSide)
    throw InputError(fmt::format("an image of {}×{} pixels: each side must be 1 to {}",
                                 a.shape(1), a.shape(0), kMaxImageSide));
  Image image = Image::uninitialized(int(a.shape(1)), int(a.shape(0)));
  std::memcpy(image.pixels.data(), a.data(), image.pixels.size() * sizeof(glm::vec3));
  return image;
}

// A call's progress= callback. The frames' watch (any of their threads) records each stage's
// latest fraction; the thread that made the call — a frame's thread 0, which asks the cancel
// check between its tiles — calls the callback with the GIL for what was recorded since, in
// order, and once more when the call is done (so each stage's end, 1, is told). An exception the
// callback raises stops the call and is raised.
class ProgressCallback {
 public:
  explicit ProgressCallback(py::object callback) : callback_(std::move(callback)) {
    if (!callback_.is_none() && !PyCallable_Check(callback_.ptr()))
      throw py::type_error(fmt::format("progress: a callable taking (stage, fraction), not {}",
                                       std::string(py::str(py::type::of(callback_).attr("__name__")))));
  }
  ProgressWatch watch() {
    if (callback_.is_none()) return {};
    return [this](const std::string& stage, double fraction) {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!pending_.empty() && pending_.back().first == stage)
        pending_.back().second = fraction;
      else
        pending_.emplace_back(stage, fraction);
    };
  }
  // With the GIL held.
  void deliver() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      told_.swap(pending_);  // the two lists trade their storage: no allocation a delivery
    }
    for (const auto& [stage, fraction] : told_) {
      if (error_) break;
      try {
        callback_(stage, fraction);
      } catch (py::error_already_set& e) {
        error_.emplace(std::move(e));
      }
    }
    told_.clear();
  }
  bool failed() const { return bool(error_); }
  [[noreturn]] void raise() { throw std::move(*error_); }

 private:
  py::object callback_;
  std::mutex mutex_;
  std::vector<std::pair<std::string, double>> pending_;  // stage, its latest fraction
  std::vector<std::pair<std::string, double>> told_;     // being delivered (GIL held)
  std::optional<py::error_already_set> error_;
};
// The callback of the call this thread is making, if it has one.
thread_local ProgressCallback* active_progress = nullptr;

// Python's Ctrl-C (and a progress= callback), asked by the thread rendering the frame between its
// tiles.
bool interrupted() {
  py::gil_scoped_acquire gil;
  if (active_progress) {
    active_progress->deliver();
    if (active_progress->failed()) return true;
  }
  return PyErr_CheckSignals() != 0;
}

// The default thread count (base/parallel.h) given back after a call: the application layer sets
// it from `threads=` for the whole of a call. (The floating-point mode the library gives back
// itself: FlushToZero, base/parallel.h.)
class KeepThreadCount {
 public:
  KeepThreadCount() : threads_(default_threads()) {}
  ~KeepThreadCount() { set_default_threads(threads_); }

 private:
  int threads_;
};

// Runs `work` with the GIL released, telling `progress` (if any) how it goes; a frame stopped by
// Ctrl-C raises KeyboardInterrupt, one stopped by the callback its exception.
template <class Work>
auto without_gil(Work&& work, ProgressCallback* progress = nullptr) {
  const KeepThreadCount kept;
  struct Active {
    explicit Active(ProgressCallback* p) { active_progress = p; }
    ~Active() { active_progress = nullptr; }
  } active(progress);
  try {
    auto result = [&] {
      py::gil_scoped_release release;
      return work();
    }();
    if (progress) progress->deliver();  // the last stage's end
    if (progress && progress->failed()) progress->raise();
    return result;
  } catch (const Cancelled&) {
    if (progress && progress->failed()) progress->raise();
    throw py::error_already_set();
  }
}

// The CLI's overrides from keyword arguments (None: the scene's own).
app::SceneOverrides overrides(const std::optional<std::string>& core,
                              const std::optional<std::string>& shading,
                              const std::optional<int>& width, const std::optional<int>& height,
                              const std::optional<int>& spp, const std::optional<int>& threads,
                              const std::optional<std::string>& interp,
                              const std::optional<std::string>& specular,
                              const std::optional<std::string>& normals,
                              const std::optional<double>& crease) {
  app::SceneOverrides o;
  o.core = core, o.shading = shading, o.width = width, o.height = height, o.spp = spp;
  o.threads = threads, o.interp = interp, o.specular = specular;
  o.normals = normals, o.crease = crease;
  app::check(o);  // as the CLI checks its flags, in its words
  return o;
}

// The view keywords render and compare take beyond their own, as the CLI's view and shadow flags:
// azimuth, elevation, up, background (sRGB, three numbers 0 to 1), shadows, ground. Any other
// keyword is a TypeError naming the nearest.
void apply_view_keywords(const py::kwargs& kw, app::SceneOverrides& o, const char* function) {
  static const std::vector<std::string> names = {"azimuth", "elevation", "up",
                                                 "background", "shadows", "ground"};
  for (const auto& [key, value] : kw) {
    const std::string k = py::str(key);
    if (k == "azimuth") o.azimuth = value.cast<double>();
    else if (k == "elevation") o.elevation = value.cast<double>();
    else if (k == "up") o.up = value.cast<std::string>();
    else if (k == "background") o.background = value.cast<std::vector<double>>();
    else if (k == "shadows") o.shadows = value.cast<bool>();
    else if (k == "ground") o.ground = value.cast<bool>();
    else
      throw py::type_error(fmt::format("{}() got an unexpected keyword argument '{}'{}", function,
                                       k, suggestion(k, names)));
  }
  app::check(o);
}

// --- Scene views: a camera, light, object or material of a scene, read and changed in place.

struct CameraView {
  ScenePtr scene;
  CameraDesc& c() const { return scene->scene.camera; }
  // A camera placed by hand is no longer fitted to the scene (nor orbiting it).
  void placed() const { c().fit = false, c().orbit = false; }
};

struct LightView {
  ScenePtr scene;
  std::size_t i;
  LightDesc& l() const {
    if (i >= scene->scene.lights.size()) throw py::index_error("the light is no longer in the scene");
    return scene->scene.lights[i];
  }
};

struct ObjectView {
  ScenePtr scene;
  std::size_t i;
  Object& o() const {
    if (i >= scene->scene.objects.size()) throw py::index_error("the object is no longer in the scene");
    return scene->scene.objects[i];
  }
};

// The material an object renders with: its scene's, the mesh's own (its first), or the default.
Material material_of(const Scene& s, const Object& o) {
  if (o.material >= 0) return s.materials[std::size_t(o.material)];
  if (!o.mesh.materials.empty()) return o.mesh.materials[0];
  return Material{};
}

// A material's colour as a property: a tuple read, a tuple written.
template <glm::vec3 Material::*colour>
Vec3 colour_get(const Material& m) {
  return tuple_of(m.*colour);
}
template <glm::vec3 Material::*colour>
void colour_set(Material& m, Vec3 v) {
  const char* name = colour == &Material::ka ? "ka" : colour == &Material::kd ? "kd" : "ks";
  m.*colour = glm::vec3(checked(name, v, colour_problem));
}

float checked_ns(double ns) {
  if (const char* why = ns_problem(ns)) throw InputError(fmt::format("ns={}: {}", ns, why));
  return float(ns);
}

void bind_material(py::module_& m) {
  py::class_<Material>(m, "Material", R"(A surface's coefficients in the Phong model.

Attributes
----------
ka, kd, ks : tuple of 3 float
    Ambient, diffuse and specular reflectance, per channel.
ns : float
    The specular exponent.
)")
      .def(py::init([](Vec3 ka, Vec3 kd, Vec3 ks, double ns) {
             Material mat;
             colour_set<&Material::ka>(mat, ka), colour_set<&Material::kd>(mat, kd);
             colour_set<&Material::ks>(mat, ks), mat.ns = checked_ns(ns);
             return mat;
           }),
           py::arg("ka") = Vec3{0.8, 0.8, 0.8}, py::arg("kd") = Vec3{0.8, 0.8, 0.8},
           py::arg("ks") = Vec3{0.2, 0.2, 0.2}, py::arg("ns") = 32.0)
      .def_property("ka", colour_get<&Material::ka>, colour_set<&Material::ka>)
      .def_property("kd", colour_get<&Material::kd>, colour_set<&Material::kd>)
      .def_property("ks", colour_get<&Material::ks>, colour_set<&Material::ks>)
      .def_property("ns", [](const Material& x) { return x.ns; },
                    [](Material& x, double v) { x.ns = checked_ns(v); })
      .def("__repr__", [](const Material& x) {
        return fmt::format("Material(ka=({}, {}, {}), kd=({}, {}, {}), ks=({}, {}, {}), ns={})",
                           x.ka.x, x.ka.y, x.ka.z, x.kd.x, x.kd.y, x.kd.z, x.ks.x, x.ks.y, x.ks.z,
                           x.ns);
      });
}

void bind_camera(py::module_& m) {
  py::class_<CameraView>(m, "Camera", R"(A scene's camera, changed in place.

Setting `eye` or `look_at` places the camera by hand: it is no longer fitted to the scene.

Attributes
----------
eye, look_at, up : tuple of 3 float
fov_y : float
    The vertical field of view, in degrees.
)")
      .def_property("eye", [](const CameraView& v) { return tuple_of(v.c().eye); },
                    [](const CameraView& v, Vec3 e) {
                      v.c().eye = checked("eye", e, finite_problem), v.placed();
                    })
      .def_property("look_at", [](const CameraView& v) { return tuple_of(v.c().look_at); },
                    [](const CameraView& v, Vec3 e) {
                      v.c().look_at = checked("look_at", e, finite_problem), v.placed();
                    })
      .def_property("up", [](const CameraView& v) { return tuple_of(v.c().up); },
                    [](const CameraView& v, Vec3 e) { v.c().up = checked("up", e, direction_problem); })
      .def_property("fov_y", [](const CameraView& v) { return v.c().fov_y_deg; },
                    [](const CameraView& v, double f) {
                      if (!(f > 0 && f < 180))  // camera_problem's rule
                        throw InputError(fmt::format("fov_y={}: must be in (0, 180)", f));
                      v.c().fov_y_deg = f;
                    });
}

void bind_light(py::module_& m) {
  py::class_<LightView>(m, "Light", R"(A light of a scene, changed in place.

Attributes
----------
directional : bool
    A directional light (`direction`) rather than a point light (`position`).
position, direction : tuple of 3 float
    Where a point light is; the direction a directional light travels.
intensity : tuple of 3 float
shadows : bool
    Whether it casts shadows.
)")
      .def_property("directional", [](const LightView& v) { return v.l().directional; },
                    [](const LightView& v, bool d) { v.l().directional = d; })
      .def_property("position", [](const LightView& v) { return tuple_of(v.l().position); },
                    [](const LightView& v, Vec3 p) {
                      v.l().position = checked("position", p, finite_problem);
                    })
      .def_property("direction", [](const LightView& v) { return tuple_of(v.l().direction); },
                    [](const LightView& v, Vec3 d) {
                      v.l().direction = checked("direction", d, direction_problem);
                    })
      .def_property("intensity", [](const LightView& v) { return tuple_of(v.l().intensity); },
                    [](const LightView& v, Vec3 i) {
                      v.l().intensity = glm::vec3(checked("intensity", i, colour_problem));
                    })
      .def_property("shadows", [](const LightView& v) { return v.l().shadows; },
                    [](const LightView& v, bool s) { v.l().shadows = s; });
}

void bind_object(py::module_& m) {
  py::class_<ObjectView>(m, "Object", R"(An object of a scene, changed in place.

Attributes
----------
label : str
translate, rotate, scale : tuple of 3 float
    Its transform: M = T · Rz · Ry · Rx · S, `rotate` in degrees about x, then y, then z.
material : Material
    The material it renders with (a copy); assign one to change it.
triangles : int
)")
      .def_property_readonly("label", [](const ObjectView& v) { return v.o().label; })
      .def_property_readonly("triangles",
                             [](const ObjectView& v) { return v.o().mesh.triangles.size(); })
      .def_property("translate",
                    [](const ObjectView& v) { return tuple_of(v.o().transform.translate); },
                    [](const ObjectView& v, Vec3 t) {
                      v.o().transform.translate = checked("translate", t, finite_problem);
                    })
      .def_property("rotate",
                    [](const ObjectView& v) { return tuple_of(v.o().transform.rotate_deg); },
                    [](const ObjectView& v, Vec3 r) {
                      v.o().transform.rotate_deg = checked("rotate", r, finite_problem);
                    })
      .def_property("scale", [](const ObjectView& v) { return tuple_of(v.o().transform.scale); },
                    [](const ObjectView& v, Vec3 s) {
                      v.o().transform.scale = checked("scale", s, scale_problem);
                    })
      .def_property("material",
                    [](const ObjectView& v) { return material_of(v.scene->scene, v.o()); },
                    [](const ObjectView& v, const Material& mat) {
                      Scene& s = v.scene->scene;
                      s.material_names.push_back(fmt::format("python {}", s.materials.size()));
                      s.materials.push_back(mat);
                      v.o().material = int(s.materials.size() - 1);
                    });
}

void bind_views(py::module_& m) {
  bind_material(m);
  bind_camera(m);
  bind_light(m);
  bind_object(m);
}

// Each of the scene's warnings (a texture or material library that cannot be read) is also a
// Python UserWarning, as the CLI prints it: `warnings` filters them, or makes them errors.
ScenePtr load(const std::string& path) {
  if (path.empty()) throw InputError("load(''): name a scene (.toml) or a model file");
  ScenePtr scene = std::make_shared<SceneFile>(load_any_scene(path));
  for (const std::string& w : scene->scene.warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
  return scene;
}

void bind_scene(py::module_& m) {
  py::class_<SceneFile, ScenePtr>(m, "Scene", R"(A scene: what `shadelab render` reads from a scene file or a model.

Made by `load`. Its camera, lights, objects (their transforms and materials) and image size
can be changed; `render`, `compare` and `sweep` take it as it is then.

Attributes
----------
name : str
    The file it was read from.
width, height : int
    The image size.
camera : Camera
lights : list of Light
objects : list of Object
ambient : tuple of 3 float
warnings : list of str
    What was read but could not be used, one located line each.
)")
      .def_property_readonly("name", [](const SceneFile& f) { return f.scene.name; })
      .def_property("width", [](const SceneFile& f) { return f.scene.image.width; },
                    [](SceneFile& f, int w) {
                      if (w < 1 || w > kMaxImageSide)
                        throw InputError(fmt::format("width={}: must be 1 to {}", w, kMaxImageSide));
                      f.scene.image.width = w;
                    })
      .def_property("height", [](const SceneFile& f) { return f.scene.image.height; },
                    [](SceneFile& f, int h) {
                      if (h < 1 || h > kMaxImageSide)
                        throw InputError(fmt::format("height={}: must be 1 to {}", h, kMaxImageSide));
                      f.scene.image.height = h;
                    })
      .def_property("ambient", [](const SceneFile& f) { return tuple_of(f.scene.ambient); },
                    [](SceneFile& f, Vec3 a) { f.scene.ambient = glm::vec3(checked("ambient", a, colour_problem)); })
      .def_property_readonly("camera", [](const ScenePtr& s) { return CameraView{s}; })
      .def_property_readonly("lights",
                             [](const ScenePtr& s) {
                               std::vector<LightView> v;
                               for (std::size_t i = 0; i < s->scene.lights.size(); ++i) v.push_back({s, i});
                               return v;
                             })
      .def_property_readonly("objects",
                             [](const ScenePtr& s) {
                               std::vector<ObjectView> v;
                               for (std::size_t i = 0; i < s->scene.objects.size(); ++i) v.push_back({s, i});
                               return v;
                             })
      .def_property_readonly("triangles", [](const SceneFile& f) { return f.scene.triangle_count(); })
      .def_property_readonly("warnings", [](const SceneFile& f) { return f.scene.warnings; })
      .def("copy", [](const SceneFile& f) { return std::make_shared<SceneFile>(f); },
           "A copy of the scene, to change without changing this one.")
      .def("__repr__", [](const SceneFile& f) {
        const Scene& s = f.scene;
        return fmt::format("<shadelab.Scene '{}': {}×{}, {} objects, {} lights, {} triangles>",
                           s.name, s.image.width, s.image.height, s.objects.size(),
                           s.lights.size(), s.triangle_count());
      });
}

// render(): the scene with the keyword overrides applied, as `shadelab render` applies them.
py::object render(const ScenePtr& scene, const std::optional<std::string>& core,
                  const std::optional<std::string>& shading, std::optional<int> width,
                  std::optional<int> height, std::optional<int> spp, std::optional<int> threads,
                  const std::optional<std::string>& interp,
                  const std::optional<std::string>& specular,
                  const std::optional<std::string>& normals, std::optional<double> crease,
                  int repeat, bool stats, const py::object& progress, const py::kwargs& view) {
  ProgressCallback callback(progress);
  app::SceneOverrides o =
      overrides(core, shading, width, height, spp, threads, interp, specular, normals, crease);
  apply_view_keywords(view, o, "render");
  SceneFile s = *scene;
  app::apply(o, s);
  app::StillOptions options;
  options.repeat = repeat;
  options.watch = callback.watch();
  const app::Still still = without_gil([&] { return app::render_still(s, options); }, &callback);
  py::array_t<float> image = array_of(still.frame.image);
  if (!stats) return std::move(image);
  return py::make_tuple(image, to_python(stats_json(still.stats)));
}

// compare's figures as a dict: `compare --stats`'s JSON itself, key for key (an infinite PSNR,
// identical images, is None there, as JSON's null).
py::object figures_of(const app::CompareResult& r, double fail) {
  return to_python(nlohmann::ordered_json::parse(app::compare_json(r, fail)));
}

py::object compare(const ScenePtr& scene, const std::string& a, const std::string& b,
                   const std::optional<std::string>& shading, std::optional<int> width,
                   std::optional<int> height, std::optional<int> spp, std::optional<int> threads,
                   const std::optional<std::string>& normals, std::optional<double> crease,
                   double fail, double fail_percent, bool heatmap, const py::object& diff_scale,
                   const py::object& progress, const py::kwargs& view) {
  ProgressCallback callback(progress);
  app::CompareOptions options;
  options.a = a, options.b = b;  // checked by app::compare as compare's flags
  options.fail = fail, options.fail_percent = fail_percent, options.heat_map = heatmap;
  options.watch = callback.watch();
  if (!diff_scale.is_none()) {  // a number, or --diff-scale's words
    const std::string text = py::isinstance<py::str>(diff_scale)
                                 ? diff_scale.cast<std::string>()
                                 : fmt::format("{}", diff_scale.cast<double>());
    if (const std::string why = app::set_diff_scale(text, options); !why.empty())
      throw py::value_error("diff_scale: " + why);
  }
  app::check(options);
  app::SceneOverrides o =
      overrides(std::nullopt, shading, width, height, spp, threads, std::nullopt, std::nullopt,
                normals, crease);
  apply_view_keywords(view, o, "compare");
  const app::CompareResult r = without_gil([&] {
    const Stopwatch sw;
    const SceneFile s = app::read_and_apply(o, [&] {
      return SceneFile{still_of(scene->scene, std::nullopt), scene->render};
    });
    return app::compare(s, options, sw.seconds());
  }, &callback);
  py::object d = figures_of(r, options.fail);
  if (!heatmap) return d;
  return py::make_tuple(d, array_of(r.heat_map), array_of(r.heat_bar));
}

// A sweep's run as a dict: sweep.csv's columns, in its order, numbers as numbers.
py::dict row_of(const SweepRun& r) {
  py::dict d;
  d["tessellation"] = r.c.tessellation;
  d["shading"] = name_of(r.c.shading);
  d["core"] = name_of(r.c.core);
  d["interp"] = name_of(r.c.interp);
  d["spp"] = r.c.spp;
  d["shadow_map"] = r.c.shadow_map;
  d["triangles"] = r.triangles;
  d["seconds"] = r.seconds;
  d["seconds_min"] = r.seconds_min;
  d["seconds_max"] = r.seconds_max;
  d["rmse"] = r.all.rmse;
  d["psnr"] = r.all.psnr;
  d["max"] = r.all.max;
  d["p99"] = r.all.p99;
  d["rmse_interior"] = r.interior.rmse;
  d["psnr_interior"] = r.interior.psnr;
  d["max_interior"] = r.interior.max;
  d["p99_interior"] = r.interior.p99;
  d["rank"] = r.rank;
  d["host"] = r.host;
  return d;
}

py::list sweep(const ScenePtr& scene, const std::vector<int>& tessellation,
               const std::vector<std::string>& shading, const std::vector<std::string>& core,
               const std::vector<int>& spp, std::optional<int> width, std::optional<int> height,
               std::optional<int> threads, int repeat, int reference_spp,
               const py::object& progress) {
  ProgressCallback callback(progress);
  app::SweepOptions options;
  options.tessellations = tessellation, options.shadings = shading, options.cores = core;
  options.spps = spp, options.width = width, options.height = height, options.threads = threads;
  options.repeat = repeat, options.reference_spp = reference_spp;
  options.watch = callback.watch();
  const app::SweepResult result = without_gil([&] {
    return app::run_sweep(app::plan_sweep(*scene, options), options);
  }, &callback);
  py::list rows;
  for (const SweepRun& r : result.report.runs) rows.append(row_of(r));
  return rows;
}

void write(const std::string& path, const py::array& a, int png_compression) {
  // Linear float values, as render returns them: an 8-bit array holds display codes, which
  // would be written as linear values 0 to 255.
  if (a.dtype().kind() != 'f')
    throw InputError(fmt::format("write(): an image of linear float values (float32, as render "
                                 "returns), not {}: for 8-bit sRGB codes, divide by 255 and "
                                 "undo the sRGB curve first",
                                 std::string(py::str(a.dtype()))));
  const Image image = image_of(a.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>());
  check_output_path(path, "");
  OutputFile file(path);
  write_image(image, file, WriteOptions{png_compression});
  file.commit();
}

void bind_load_function(py::module_& m) {
  m.def("load", &load, py::arg("path"), R"(Read a scene file (.toml) or a model file as a Scene.

Parameters
----------
path : str
    A scene file, or a model (.obj, .ply, .off, .stl, .gltf, .glb) framed as `shadelab render
    MODEL` frames it.

Returns
-------
Scene

Raises
------
ValueError
    The file is missing or malformed; the message says where (`scene.toml:12:5: ...`).
)");
}

void bind_render_function(py::module_& m) {
  m.def("render", &render, py::arg("scene").none(false), py::kw_only(), py::arg("core") = "raycast",
        py::arg("shading") = "phong", py::arg("width") = py::none(),
        py::arg("height") = py::none(), py::arg("spp") = 1, py::arg("threads") = py::none(),
        py::arg("interp") = "perspective", py::arg("specular") = "phong",
        py::arg("normals") = py::none(), py::arg("crease") = py::none(), py::arg("repeat") = 1,
        py::arg("stats") = false, py::arg("progress") = py::none(),
        R"(Render a still of the scene.

The keyword arguments are `shadelab render`'s flags; None keeps the scene's own value. The GIL
is released while the frame renders; Ctrl-C stops it (KeyboardInterrupt).

Parameters
----------
scene : Scene
core : {"raycast", "scanline", "reference"}
shading : {"flat", "gouraud", "phong"}
width, height : int, optional
    The image size (a fitted camera is fitted again at it).
spp : int
    Samples a pixel, a square (1, 4, 9, ...).
threads : int, optional
    0 or None: every core.
interp : {"perspective", "screen"}
    The scanline core's interpolation.
specular : {"phong", "blinn"}
normals : {"average", "area", "angle", "file", "auto"}, optional
    A mesh's normals (`--normals`): a model's, or a scene's mesh objects'.
crease : float, optional
    A mesh's crease angle in degrees, 0 to 180 (`--crease`): faces meeting at a sharper angle
    are not smoothed together.
repeat : int
    Frames rendered; the first a warm-up, the stats' time the median of the rest.
stats : bool
    Also return the stats, as `render --stats` writes them.
progress : callable, optional
    Called as progress(stage, fraction) while the frames render — stage the core's name,
    fraction 0 to 1 — up to 10 times a second and at 1 when the stage ends, on the calling
    thread; an exception it raises stops the render and is raised.
azimuth, elevation : float, optional
    A fitted camera's view (`--azimuth`, `--elevation`), degrees.
up : {"+y", "-y", "+z", "-z", "+x", "-x"}, optional
    The model's up axis (`--up`).
background : sequence of 3 float, optional
    The background in sRGB, each 0 to 1 (`--background`).
shadows, ground : bool, optional
    Lights cast shadows; a ground under a fitted model (`--shadows`, `--ground`).

Returns
-------
image : numpy.ndarray of float32, shape (height, width, 3)
    Linear RGB, row 0 at the top: the pixels of the EXR `shadelab render -o still.exr` writes.
stats : dict
    With `stats=True`, the tuple (image, stats).
)");
}

void bind_compare_function(py::module_& m) {
  m.def("compare", &compare, py::arg("scene").none(false), py::kw_only(), py::arg("a") = "raycast",
        py::arg("b") = "scanline", py::arg("shading") = py::none(),
        py::arg("width") = py::none(), py::arg("height") = py::none(), py::arg("spp") = py::none(),
        py::arg("threads") = py::none(), py::arg("normals") = py::none(),
        py::arg("crease") = py::none(), py::arg("fail") = 1.0 / 255.0,
        py::arg("fail_percent") = 0.01, py::arg("heatmap") = false,
        py::arg("diff_scale") = py::none(), py::arg("progress") = py::none(),
        R"(Render the scene with two cores and hold the images against each other.

Parameters
----------
scene : Scene
a, b : {"raycast", "scanline", "reference"}
shading : {"flat", "gouraud", "phong"}, optional
width, height, spp, threads : int, optional
normals : {"average", "area", "angle", "file", "auto"}, optional
crease : float, optional
    As `render`'s.
fail : float
    A pixel whose error exceeds this is "off".
fail_percent : float
    The comparison passes when at most this % of pixels are off.
heatmap : bool
    Also return the error heat map and its colour bar.
diff_scale : float or str, optional
    The heat map's scale, as compare's --diff-scale: the error shown white, "log"
    (logarithmic over 3 decades up to the default, max(max_error, fail)) or "log:E".
progress : callable, optional
    As `render`'s: each core's frames in turn, the stage its name.
azimuth, elevation, up, background, shadows, ground : optional
    As `render`'s.

Returns
-------
figures : dict
    The keys of `shadelab compare --stats`'s JSON, in its order: "rmse", "psnr" (None for equal
    images), "max_error", "max_at", "p99" (the 99th percentile of the per-pixel error),
    "over_threshold" (pixels off), "over_fraction", "non_finite" (pixels NaN or infinite in
    either image: each off, and a failure), "visibility_agreement" (None with the reference
    core), "threshold", "pass", each core's stats "a" and "b", and "shadow_disagreement".
heatmap, bar : numpy.ndarray of float32, shapes (height, width, 3) and (rows, width, 3)
    With `heatmap=True`, the tuple (figures, heatmap, bar): the map at the images' size, and
    the colour bar with its ticks and name that `compare -o` writes under it.
)");
}

void bind_sweep_function(py::module_& m) {
  m.def("sweep", &sweep, py::arg("scene").none(false), py::kw_only(),
        py::arg("tessellation") = std::vector<int>{4, 8, 16, 32, 64},
        py::arg("shading") = std::vector<std::string>{"flat", "gouraud", "phong"},
        py::arg("core") = std::vector<std::string>{"raycast", "scanline"},
        py::arg("spp") = std::vector<int>{1, 4}, py::arg("width") = py::none(),
        py::arg("height") = py::none(), py::arg("threads") = py::none(),
        py::arg("repeat") = 5, py::arg("reference_spp") = 64, py::arg("progress") = py::none(),
        R"(Time every combination and measure it against the true surfaces.

Parameters
----------
scene : Scene
    A scene of shapes (a sweep measures tessellations against their true surfaces).
tessellation, spp : list of int
shading, core : list of str
width, height, threads : int, optional
repeat : int
    Frames a combination: the first a warm-up, the time the median of the rest.
reference_spp : int
    Samples a pixel of the reference image.
progress : callable, optional
    As `render`'s: the stages "reference" (the true surfaces' image) and "sweep" (the runs).

Returns
-------
list of dict
    The rows of `shadelab sweep`'s sweep.csv, numbers as numbers.
)");
}

void bind_write_function(py::module_& m) {
  m.def("write", &write, py::arg("path"), py::arg("image"), py::kw_only(),
        py::arg("png_compression") = WriteOptions::kDefaultPngCompression,
        R"(Write an image as `shadelab render -o PATH` would.

Parameters
----------
path : str
    Its format by its extension (.png, .exr, .tif, .jpg, ...); written whole or not at all.
image : array_like, shape (height, width, 3)
    Linear RGB (float32; encoded to sRGB for an 8-bit format).
png_compression : int
)");
}

}  // namespace

void bind(py::module_& m) {
  m.doc() = R"(shadelab: still images of triangle scenes on the CPU, by ray casting (Embree) and by
scan conversion, shaded flat, Gouraud or Phong.

    import shadelab
    scene = shadelab.load("scenes/teapot.toml")
    image = shadelab.render(scene, core="scanline", shading="gouraud")   # (H, W, 3) float32

Errors raise ValueError (bad input: the message names the file and line, as the CLI's does),
RuntimeError or MemoryError (a failure while running).)";
  m.attr("__version__") = SHADELAB_MODULE_VERSION;
  bind_views(m);
  bind_scene(m);
  bind_load_function(m);
  bind_render_function(m);
  bind_compare_function(m);
  bind_sweep_function(m);
  bind_write_function(m);
  set_cancel_check(&interrupted);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const RunError& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
}

}  // namespace shadelab::python

PYBIND11_MODULE(shadelab, m) {
  shadelab::python::bind(m);
}
