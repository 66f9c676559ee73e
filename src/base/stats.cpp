#include "base/stats.h"

#include <algorithm>


namespace shadelab {

double RenderStats::samples_per_second() const {
  return seconds.render > 0 ? double(width) * height * spp / seconds.render : 0.0;
}

nlohmann::ordered_json stats_json(const RenderStats& s) {
  const Timings& t = s.seconds;
  nlohmann::ordered_json j;
  j["scene"] = s.scene;
  j["core"] = s.core;
  j["shading"] = s.shading;
  j["specular"] = s.specular;
  j["width"] = s.width;
  j["height"] = s.height;
  j["spp"] = s.spp;
  j["threads"] = s.threads;
  j["triangles"] = s.triangles;
  j["objects"] = s.objects;
  j["lights"] = s.lights;
  j["frames"] = s.frames;
  j["seconds"] = {{"load", t.load},     {"prepare", t.prepare},       {"build", t.build},
                  {"setup", t.setup},   {"render", t.render},         {"render_min", t.render_min},
                  {"render_first", t.render_first}, {"write", t.write}, {"total", t.total}};
  j["samples_per_second"] = s.samples_per_second();
  return j;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace shadelab
