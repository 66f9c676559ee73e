#include "shadelab/stats.h"

#include <algorithm>

#include <fmt/format.h>

namespace shadelab {

double RenderStats::samples_per_second() const {
  return seconds.render > 0 ? double(width) * height * spp / seconds.render : 0.0;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          out += fmt::format("\\u{:04x}", int(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

std::string to_json(const RenderStats& s, int indent) {
  const std::string pad(std::size_t(indent), ' ');
  const Timings& t = s.seconds;
  return fmt::format(
      "{{\n"
      "{0}  \"scene\": {1},\n{0}  \"core\": {2},\n{0}  \"shading\": {3},\n{0}  \"specular\": {4},\n"
      "{0}  \"width\": {5},\n{0}  \"height\": {6},\n{0}  \"spp\": {7},\n{0}  \"threads\": {8},\n"
      "{0}  \"triangles\": {9},\n{0}  \"objects\": {10},\n{0}  \"lights\": {11},\n"
      "{0}  \"frames\": {19},\n"
      "{0}  \"seconds\": {{\"load\": {12:.6f}, \"prepare\": {13:.6f}, \"build\": {14:.6f}, "
      "\"setup\": {20:.6f}, \"render\": {15:.6f}, \"render_min\": {21:.6f}, "
      "\"render_first\": {22:.6f}, \"write\": {16:.6f}, \"total\": {17:.6f}}},\n"
      "{0}  \"samples_per_second\": {18:.1f}\n{0}}}",
      pad, json_string(s.scene), json_string(s.core), json_string(s.shading),
      json_string(s.specular), s.width, s.height, s.spp, s.threads, s.triangles, s.objects,
      s.lights, t.load, t.prepare, t.build, t.render, t.write, t.total, s.samples_per_second(),
      s.frames, t.setup, t.render_min, t.render_first);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace shadelab
