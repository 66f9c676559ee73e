// The scanline core's shadows: a depth map rendered from each shadowing light by scan
// conversion — a cube of six 90° faces round a point light, one orthographic face fitted to the
// scene's bounds for a directional light — and looked up at each sample's point with a constant
// and a slope-scaled bias, one depth test or percentage-closer filtering over k × k texels.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "shadelab/prepare.h"
#include "shadelab/scene.h"
#include "tile/hits.h"
#include "tile/tiles.h"

namespace shadelab {

// The bytes the maps of `lighting`'s shadowing lights take at `size` texels a side.
std::size_t shadow_map_bytes(const Lighting& lighting, int size);

struct MapBins;  // a thread's triangles of a face, binned to its tiles (shadow_maps.cpp)
struct ShadowLanes;  // shading/shading.h

class ShadowMaps {
 public:
  ShadowMaps(const PreparedScene& ps, ShadowMapSettings settings);
  ~ShadowMaps();
  // Renders each shadowing light's map from the prepared scene's positions, its faces' tiles
  // spread over `threads` threads: of each face only the window of texels that the points the
  // camera can see may look up and that a caster covers (shadow_windows.h; none for a face
  // where there are no such texels), of the objects that may cast (shadow_casters.h). Once: the
  // prepared scene, and so the lights, the geometry and the camera, do not change under a
  // core, and the next frame keeps the maps. Throws RunError when the maps cannot be held.
  void render(int threads);
  // The texels the maps hold (their windows' areas).
  std::size_t texels() const;
  // hits.visibility(l) for the block's samples, every shadowing light l (shadow_lanes' points):
  // lit without a lookup where no lane's triangle can reach a window (shadowed_triangles).
  void look_up(const Tile& tile, TileHits& hits) const;

  // One face: a view from the light and its depths (+∞ where nothing is seen).
  struct Face {
    glm::vec3 origin{0.f};  // camera-relative: the light (point) or the box's centre (directional)
    glm::vec3 forward{0.f, 0.f, -1.f}, right{1.f, 0.f, 0.f}, up{0.f, 1.f, 0.f};
    bool orthographic = false;
    float half_extent = 1.f;  // orthographic: half the side of the square it covers
    float near = 0.f;         // perspective: the near plane's distance
    // The window of the size² texel grid the face holds: columns [x0, x0 + w), rows [y0, y0 + h)
    // (w = h = 0: no receiver looks up a texel a caster covers, and it is not rendered). A
    // lookup outside it is lit: no caster is there.
    int x0 = 0, y0 = 0, w = 0, h = 0;
    // w × h, row-major from the window's top: the nearest surface seen, as a key that grows
    // nearer the light — 1/z of its view depth z along forward (perspective), −z
    // (orthographic); −∞ where nothing is seen. Part of its light's one block of keys
    // (ShadowMaps::keys_), face after face.
    float* depth = nullptr;
  };

  // Per shadowing light (Light::shadow_index) its faces, once rendered.
  const std::vector<std::vector<Face>>& faces() const { return faces_; }

 private:
  // Per shadowing light, per triangle, whether it casts (empty: every triangle does).
  std::vector<std::vector<char>> triangle_casters() const;
  // Shadowing light l's faces, into one block of keys (keys_, cubes_), of the triangles
  // `casts` marks (triangle_casters()[l]) whose balls may fall on the face (`reaches`, as
  // find_windows gives it; empty: every triangle may).
  void render_faces(std::size_t l, const std::vector<char>& casts,
                    const std::vector<std::uint8_t>& reaches, int threads);
  // One face's window, face `number` of its light's, of the triangles `casts` marks (every one
  // where it is empty) whose bit `number` of `reaches` is set (every one where it is empty).
  void render_face(Face& face, const std::vector<char>& casts,
                   const std::vector<std::uint8_t>& reaches, int number, int threads) const;
  // Where a receiver looks its shadow up: its face, the texel it falls in and its key (no face:
  // lit without a test, the light behind it).
  struct Probe {
    const Face* face = nullptr;
    int cx = 0, cy = 0;
    float receiver = 0.f;
  };
  // The probe of `light`'s faces at camera-relative point O with unit geometric normal g.
  Probe locate(const Face* faces, const glm::vec3& O, const glm::vec3& g,
               const glm::vec3& to_light, bool directional) const;
  // locate() of a point light's cube for each of a block's lanes (face −1: none), in one loop.
  struct Lanes {
    alignas(64) int face[kLanes], cx[kLanes], cy[kLanes];
    alignas(64) float receiver[kLanes];
  };
  void locate_cube(const Face* faces, const ShadowLanes& S, const Light& light, Lanes& out) const;
  // A point light's six windows (Face::x0 …, the last column and row) and their offsets in the
  // light's block of keys, as arrays a lane loop can index by face.
  struct CubeWindows {
    int x0[6] = {}, y0[6] = {}, x1[6] = {}, y1[6] = {}, w[6] = {}, offset[6] = {};
    struct Of {  // face g's
      int x0, y0, x1, y1, w, offset;
    };
    Of of(int g) const { return {x0[g], y0[g], x1[g], y1[g], w[g], offset[g]}; }
  };
  // The one-test lookup of a point light's lanes (no filter): visible[i] for the lanes that
  // matter and have a face.
  static void test_cube(const CubeWindows& w, const float* keys, const Lanes& lanes,
                        const int* matters, float* visible);
  // The probe's visibility: one test, or the fraction of k × k (pcf).
  float visibility(const Probe& p) const;
  int filter_size() const { return settings_.filter == ShadowFilter::Pcf ? settings_.pcf : 1; }

  const PreparedScene& ps_;
  ShadowMapSettings settings_;
  // Each thread's bins of a face's triangles (MapBins): kept from face to face and frame to
  // frame.
  mutable std::vector<MapBins> bins_;
  std::vector<std::vector<Face>> faces_;  // per shadowing light: 6 faces, or 1
  // Per shadowing light, its faces' keys in one block, face after face: one index finds a
  // texel of any face (the point light's lookup gathers them in one vector loop).
  std::vector<std::unique_ptr<float[]>> keys_;
  std::vector<CubeWindows> cubes_;  // per shadowing light (a point light's; else unused)
  std::vector<char> shadowed_;            // shadowed_triangles()
  bool rendered_ = false;
};

}  // namespace shadelab
