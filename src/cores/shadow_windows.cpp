#include "cores/shadow_windows.h"

#include <algorithm>
#include <cmath>

#include "cores/shadow_casters.h"
#include "tile/tiles.h"

namespace shadelab {

namespace {

// The texels round a receiver's that its lookup may read: one for float's rounding of where it
// falls, and a filter's reach.
int receiver_margin(const ShadowMapSettings& s) {
  return 1 + (s.filter == ShadowFilter::Pcf ? s.pcf / 2 : 0);
}

// Whether the camera can see a point of a ball: in front of its near plane and inside the
// four side planes of its view. The camera's constants made once for the many balls.
struct ViewTest {
  glm::dvec3 right, up, forward;
  double near, tx, ty, kx, ky;  // kx, ky: a ball's radius moves a side plane by r·kx, r·ky
  explicit ViewTest(const CameraFrame& cam)
      : right(cam.right),
        up(cam.up),
        forward(cam.forward),
        near(cam.near),
        tx(double(cam.tan_half_fov) * double(cam.aspect)),
        ty(cam.tan_half_fov),
        // The side plane x = tx·z has the outward normal (1, −tx)/√(1 + tx²); y likewise.
        kx(std::sqrt(1.0 + tx * tx)),
        ky(std::sqrt(1.0 + ty * ty)) {}
  bool sees(const Ball& b) const {
    const glm::dvec3 c = b.c;
    const double x = glm::dot(c, right), y = glm::dot(c, up), z = glm::dot(c, forward);
    if (z + b.r < near) return false;
    const double rx = b.r * kx, ry = b.r * ky;
    return x - tx * z <= rx && -x - tx * z <= rx && y - ty * z <= ry && -y - ty * z <= ry;
  }
};

// A window of a face's plane, in its coordinates: [−1, 1]² is the whole face.
struct PlaneWindow {
  double x0 = HUGE_VAL, y0 = HUGE_VAL, x1 = -HUGE_VAL, y1 = -HUGE_VAL;
  void add(double lx, double ly, double hx, double hy) {
    x0 = std::min(x0, lx), y0 = std::min(y0, ly), x1 = std::max(x1, hx), y1 = std::max(y1, hy);
  }
  void add(const PlaneWindow& w) { add(w.x0, w.y0, w.x1, w.y1); }
};

// A face's frame in double, made once for the many balls a face is asked about.
struct FaceFrame {
  glm::dvec3 origin, right, up, forward;
  bool orthographic;
  double half_extent, near;
  explicit FaceFrame(const ShadowMaps::Face& f)
      : origin(f.origin), right(f.right), up(f.up), forward(f.forward),
        orthographic(f.orthographic), half_extent(f.half_extent), near(f.near) {}
};
// Every face's frame, its light's faces after each other.
std::vector<FaceFrame> frames_of(const std::vector<std::vector<ShadowMaps::Face>>& faces) {
  std::vector<FaceFrame> frames;
  for (const std::vector<ShadowMaps::Face>& fs : faces)
    for (const ShadowMaps::Face& f : fs) frames.emplace_back(f);
  return frames;
}

// Where the ball's points can fall on the face: nothing when the ball misses the face's 90°
// pyramid (perspective) and the whole face when it reaches the light's near plane.
PlaneWindow ball_window(const FaceFrame& f, const Ball& b) {
  PlaneWindow w;
  const glm::dvec3 rel = b.c - f.origin;
  const double x = glm::dot(rel, f.right), y = glm::dot(rel, f.up), z = glm::dot(rel, f.forward),
               r = b.r;
  if (f.orthographic) {
    const double e = f.half_extent;
    w.add((x - r) / e, (y - r) / e, (x + r) / e, (y + r) / e);
    return w;
  }
  const double k = r * std::sqrt(2.0);  // the side planes x = ±z, y = ±z, normals (±1, −1)/√2
  if (x - z > k || -x - z > k || y - z > k || -y - z > k) return w;
  if (z - r <= f.near) {
    w.add(-1.0, -1.0, 1.0, 1.0);
    return w;
  }
  // Every point of the ball has depth in [z − r, z + r] > 0 and x in [x − r, x + r]: x/depth is
  // at most (x + r)/(z ∓ r) and at least (x − r)/(z ± r), the sign as the numerator's.
  const auto hi = [&](double p) { return (p + r) / (p + r >= 0.0 ? z - r : z + r); };
  const auto lo = [&](double p) { return (p - r) / (p - r >= 0.0 ? z + r : z - r); };
  w.add(lo(x), lo(y), hi(x), hi(y));
  return w;
}

// The texels a plane window touches and `margin` more round it, within the face: columns
// [u0, u1), rows [v0, v1) (empty where u0 ≥ u1 or v0 ≥ v1).
struct TexelWindow {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
};
TexelWindow texel_window(const PlaneWindow& pw, int size, int margin) {
  if (!(pw.x0 <= pw.x1 && pw.y0 <= pw.y1)) return {};
  const auto texel = [&](double t) {  // clamped in double first: no int overflows
    return int(std::floor(std::clamp(0.5 * (t + 1.0) * size, -1.0, double(size) + 1.0)));
  };
  // u = (x + 1)·size/2 from the left, v = (1 − y)·size/2 from the top.
  return {std::max(0, texel(pw.x0) - margin), std::max(0, texel(-pw.y1) - margin),
          std::min(size, texel(pw.x1) + 1 + margin), std::min(size, texel(-pw.y0) + 1 + margin)};
}

// A face's window: the texels both where receivers fall (with `margin` more, a filter's reach)
// and where casters do (with one more, the scan's inclusive edges and rounding), out to whole
// tiles of the face's grid of kMapTile² (so that each texel is scanned by the tile it has in a
// whole face, its barycentrics stepped from the same row start: the same float, bit for bit).
void set_window(ShadowMaps::Face& f, const PlaneWindow& seen, const PlaneWindow& cast, int size,
                int margin) {
  f.x0 = f.y0 = f.w = f.h = 0;
  const TexelWindow a = texel_window(seen, size, margin), b = texel_window(cast, size, 1);
  const int u0 = std::max(a.u0, b.u0), u1 = std::min(a.u1, b.u1);
  const int v0 = std::max(a.v0, b.v0), v1 = std::min(a.v1, b.v1);
  if (u0 >= u1 || v0 >= v1) return;
  const auto down = [](int t) { return t / kMapTile * kMapTile; };
  const auto up = [&](int t) { return std::min(size, (t + kMapTile - 1) / kMapTile * kMapTile); };
  f.x0 = down(u0), f.y0 = down(v0), f.w = up(u1) - f.x0, f.h = up(v1) - f.y0;
}

// Ball b's texels on face f with `margin` more (its points' texels, rounded in float, and a
// filter's reach): whether they meet the face's window.
bool meets_window(const ShadowMaps::Face& f, const FaceFrame& frame, const Ball& b, int size,
                  int margin) {
  if (f.w == 0) return false;
  const TexelWindow t = texel_window(ball_window(frame, b), size, margin);
  return std::max(t.u0, f.x0) < std::min(t.u1, f.x0 + f.w) &&
         std::max(t.v0, f.y0) < std::min(t.v1, f.y0 + f.h);
}

}  // namespace

void find_windows(const PreparedScene& ps, const ShadowMapSettings& settings,
                  const std::vector<std::vector<char>>& casts,
                  std::vector<std::vector<ShadowMaps::Face>>& faces, int threads,
                  std::vector<std::vector<std::uint8_t>>& reaches) {
  const int size = settings.size;
  reaches.assign(faces.size(), {});  // empty: every triangle may reach every face
  if (!settings.windows) {
    for (std::vector<ShadowMaps::Face>& fs : faces)
      for (ShadowMaps::Face& f : fs) f.x0 = f.y0 = 0, f.w = f.h = size;
    return;
  }
  const int margin = receiver_margin(settings);
  std::vector<std::size_t> first{0};  // faces[l]'s windows from seen[first[l]], cast[first[l]]
  for (const auto& fs : faces) first.push_back(first.back() + fs.size());
  std::vector<PlaneWindow> seen(first.back()), cast(first.back());
  const std::vector<FaceFrame> frames = frames_of(faces);
  const std::size_t nt = ps.triangles.size();
  const std::ptrdiff_t blocks = std::ptrdiff_t((nt + kBallBlock - 1) / kBallBlock);
  for (std::size_t l = 0; l < faces.size(); ++l)
    if (faces[l].size() <= 8) reaches[l].assign(nt, 0);
#pragma omp parallel num_threads(resolve_threads(threads))
  {
    std::vector<PlaneWindow> my_seen(seen.size()), my_cast(cast.size());
    ReceiverBalls balls;
    const ViewTest view_test(ps.camera);
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t block = 0; block < blocks; ++block) {
      const std::size_t start = std::size_t(block) * kBallBlock;
      const int count = int(std::min<std::size_t>(kBallBlock, nt - start));
      receiver_balls(ps, start, count, balls);
      for (int k = 0; k < count; ++k) {
        const std::size_t i = start + std::size_t(k);
        const Ball b{glm::dvec3(balls.x[k], balls.y[k], balls.z[k]), balls.r[k]};
        const bool view = view_test.sees(b);
        for (std::size_t l = 0; l < faces.size(); ++l) {
          const bool casting = casts[l].empty() || casts[l][i];
          if (!view && !casting) continue;
          std::uint8_t reach = 0;
          for (std::size_t f = 0; f < faces[l].size(); ++f) {
            const PlaneWindow piece = ball_window(frames[first[l] + f], b);
            if (view) my_seen[first[l] + f].add(piece);
            if (!casting) continue;
            my_cast[first[l] + f].add(piece);
            if (piece.x0 <= piece.x1) reach = std::uint8_t(reach | 1u << (f & 7));
          }
          if (!reaches[l].empty()) reaches[l][i] = reach;
        }
      }
    }
#pragma omp critical
    for (std::size_t w = 0; w < seen.size(); ++w) seen[w].add(my_seen[w]), cast[w].add(my_cast[w]);
  }
  for (std::size_t l = 0; l < faces.size(); ++l)
    for (std::size_t f = 0; f < faces[l].size(); ++f)
      set_window(faces[l][f], seen[first[l] + f], cast[first[l] + f], size, margin);
}

std::vector<char> shadowed_triangles(const PreparedScene& ps, const ShadowMapSettings& settings,
                                     const std::vector<std::vector<char>>& casts,
                                     const std::vector<std::vector<ShadowMaps::Face>>& faces,
                                     int threads) {
  // A caster's ball (of some light) meets that light's windows where the camera sees it: its
  // texels are in both windows the face's is the meet of. So only the triangles that cast for
  // no light are looked at — none where every triangle casts.
  if (!settings.windows || std::all_of(casts.begin(), casts.end(),
                                       [](const std::vector<char>& c) { return c.empty(); }))
    return {};
  const std::ptrdiff_t nt = std::ptrdiff_t(ps.triangles.size());
  std::vector<char> shadowed(std::size_t(nt), 1);
  const int margin = receiver_margin(settings);
  const std::vector<FaceFrame> frames = frames_of(faces);
  const ViewTest view_test(ps.camera);
#pragma omp parallel for schedule(static) num_threads(resolve_threads(threads))
  for (std::ptrdiff_t i = 0; i < nt; ++i) {
    bool casting = false;
    for (const std::vector<char>& c : casts) casting = casting || c.empty() || c[std::size_t(i)];
    if (casting) continue;
    const Ball b = receiver_ball(ps, std::size_t(i));
    if (!view_test.sees(b)) continue;  // never sampled
    bool meets = false;
    for (std::size_t l = 0, at = 0; l < faces.size() && !meets; ++l)
      for (std::size_t f = 0; f < faces[l].size() && !meets; ++f, ++at)
        meets = meets_window(faces[l][f], frames[at], b, settings.size, margin);
    shadowed[std::size_t(i)] = meets;
  }
  return shadowed;
}

}  // namespace shadelab
