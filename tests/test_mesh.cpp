// Mesh files: the OFF and PLY readers' exact errors, Assimp's formats, welding and degenerate faces.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include <fmt/format.h>

#include "scene/objects.h"
#include "shadelab/error.h"
#include "shadelab/mesh.h"
#include "util.h"

namespace shadelab {
namespace {

std::string load_error(const test::TempDir& dir, const std::string& name, const std::string& text) {
  return test::mesh_error(dir.write(name, text));
}

TEST(Mesh, OffQuadIsTwoTrianglesOfOnePolygon) {
  test::TempDir dir;
  const Mesh m = load_mesh(
      dir.write("q.off", "OFF\n# a comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"));
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(m.triangles[1], glm::uvec3(0, 2, 3));
  EXPECT_EQ(m.polygons[0], m.polygons[1]);
}

// Whether q lies inside the polygon (even-odd rule, in x and y).
bool inside(const std::vector<glm::dvec2>& poly, glm::dvec2 q) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    if ((poly[i].y > q.y) != (poly[j].y > q.y) &&
        q.x < poly[j].x + (q.y - poly[j].y) * (poly[i].x - poly[j].x) / (poly[i].y - poly[j].y))
      in = !in;
  return in;
}

// A concave polygon is cut into triangles that cover it and no more, in its own winding: an L
// whose first corner sees outside it (a fan from there covers half the missing square), and a
// ring as LightWave writes one (the outer circle, a bridge, the inner circle back), each in the
// xy plane and tilted away from it, wound either way. The triangles keep the polygon's facing,
// their areas sum to its area, and each one's centroid is inside it.
TEST(Mesh, AConcavePolygonIsCutIntoTrianglesInsideIt) {
  std::vector<glm::dvec2> l = {{2, 1}, {1, 1}, {1, 2}, {0, 2}, {0, 0}, {2, 0}};
  std::vector<glm::dvec2> ring;
  for (int i = 0; i <= 32; ++i) ring.emplace_back(3 * std::cos(i * M_PI / 16), 3 * std::sin(i * M_PI / 16));
  for (int i = 32; i >= 0; --i) ring.emplace_back(2 * std::cos(i * M_PI / 16), 2 * std::sin(i * M_PI / 16));
  const std::pair<const char*, std::vector<glm::dvec2>> shapes[] = {{"L", l}, {"ring", ring}};
  test::TempDir dir;
  for (const auto& [shape, poly] : shapes) {
    for (const bool tilted : {false, true}) {
      for (const bool reversed : {false, true}) {
        SCOPED_TRACE(fmt::format("{}, tilted {}, reversed {}", shape, tilted, reversed));
        std::vector<glm::dvec2> corners = poly;
        if (reversed) std::reverse(corners.begin(), corners.end());
        // Into 3D: the polygon's x and y along two axes of a plane (tilted: 35° about x).
        const double t = tilted ? 35 * M_PI / 180 : 0.0;
        const glm::dvec3 ex(1, 0, 0), ey(0, std::cos(t), std::sin(t));
        // The ring's corners 0 and 32 close it twice (the bridge's ends): one vertex each.
        std::string off = "OFF\n";
        std::vector<glm::dvec2> unique;
        std::vector<std::size_t> index;
        for (const glm::dvec2& c : corners) {
          const auto at = std::find(unique.begin(), unique.end(), c);
          index.push_back(std::size_t(at - unique.begin()));
          if (at == unique.end()) unique.push_back(c);
        }
        off += fmt::format("{} 1 0\n", unique.size());
        for (const glm::dvec2& c : unique) {
          const glm::dvec3 p = c.x * ex + c.y * ey;
          off += fmt::format("{} {} {}\n", p.x, p.y, p.z);
        }
        off += std::to_string(index.size());
        for (const std::size_t i : index) off += " " + std::to_string(i);
        const Mesh m = load_mesh(dir.write("p.off", off + "\n"));
        const glm::dvec3 facing = glm::cross(ex, ey) * (reversed ? -1.0 : 1.0);
        double area = 0.0, polygon_area = 0.0;
        for (std::size_t i = 0; i < corners.size(); ++i)
          polygon_area += (corners[i].x * corners[(i + 1) % corners.size()].y -
                           corners[(i + 1) % corners.size()].x * corners[i].y) / 2;
        ASSERT_FALSE(m.triangles.empty());
        for (const glm::uvec3& tri : m.triangles) {
          const glm::dvec3 a(m.positions[tri.x]), b(m.positions[tri.y]), c(m.positions[tri.z]);
          const glm::dvec3 n = glm::cross(b - a, c - a);
          EXPECT_GT(glm::dot(n, facing), 0.0);
          area += glm::length(n) / 2;
          const glm::dvec3 centroid = (a + b + c) / 3.0;
          EXPECT_TRUE(inside(poly, {glm::dot(centroid, ex), glm::dot(centroid, ey)}));
        }
        EXPECT_NEAR(area, std::abs(polygon_area), 1e-5 * std::abs(polygon_area));
        EXPECT_TRUE(std::all_of(m.polygons.begin(), m.polygons.end(),
                                [](std::uint32_t p) { return p == 0; }));
      }
    }
  }
}

TEST(Mesh, OffErrorsNameTheLineAndFace) {
  test::TempDir dir;
  const std::string p = (dir / "m.off").string();
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"),
            p + ":6: face 0: index 9 out of range (the mesh has 3 vertices)");
  // One past the last vertex: the reader's own error, with its line.
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            p + ":6: face 0: index 3 out of range (the mesh has 3 vertices)");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
            p + ":4: vertex 1: coordinate is not finite");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n"),
            p + ":4: vertex 1: coordinate is not finite");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"),
            p + ": no triangles: 3 vertices and no faces (points or lines, not a surface)");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n0 0 0\n"), p + ": no triangles (no vertices either)");
  const std::string liar = "OFF\n1000000000 5 0\n0 0 0\n";
  EXPECT_EQ(load_error(dir, "m.off", liar),
            p + ":2: header declares 1000000000 vertices and 5 faces, more than the file's " +
                std::to_string(liar.size()) + " bytes can hold");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n# the size is not what is short\n"),
            p + ":5: file ends after 2 of 3 vertices");
  EXPECT_EQ(load_error(dir, "m.off", "PLY\n"),
            p + ":1: not an OFF file (it must start with 'OFF', or a variant such as 'COFF' or "
                "'NOFF')");
  EXPECT_EQ(load_error(dir, "m.off", ""), p + ": empty file");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            p + ":6: face 0: 2 vertices (a face needs 3 to 65536)");
}

// Geomview's variants of the keyword, [ST][C][N]OFF, as other authors' files use them (CGAL's
// scans are COFF): after a vertex's position come its normal (N: read, one a vertex), its colour
// (C) and its texture coordinates (ST), both ignored, as a face's trailing colour is. 4OFF, nOFF
// and binary OFF are refused by name.
TEST(Mesh, OffVariantsCarryNormalsColoursAndTextureCoordinates) {
  test::TempDir dir;
  const std::string face = "3 0 1 2 255 0 0\n";  // a face's colour after its corners
  const Mesh plain = load_mesh(dir.write("plain.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n" + face));
  // A comment before the keyword; colours as four integers.
  const Mesh coloured = load_mesh(dir.write(
      "c.off",
      "# made by hand\nCOFF\n3 1 0\n0 0 0 192 192 192 255\n1 0 0 1 2 3 4\n0 1 0 9 9 9 9\n" + face));
  EXPECT_EQ(coloured.positions, plain.positions);
  EXPECT_EQ(coloured.triangles, plain.triangles);
  EXPECT_TRUE(coloured.normals.empty());
  // Every field: position, normal, colour (RGBA floats), texture coordinates.
  const Mesh all = detail::read_off(
      "STCNOFF 3 1 0\n0 0 0  0 0 1  0.5 0.5 0.5 1  0 0\n1 0 0  0 0.6 0.8  1 0 0 1  1 0\n"
      "0 1 0  0 -1 0  0 1 0 1  0 1\n3 0 1 2\n",
      "all.off");
  EXPECT_EQ(all.positions, plain.positions);
  EXPECT_EQ(all.normals, (std::vector<glm::vec3>{{0, 0, 1}, {0, 0.6f, 0.8f}, {0, -1, 0}}));
  EXPECT_TRUE(all.normal_corners.empty());  // one a vertex
  EXPECT_EQ(all.triangles, plain.triangles);
  // A file's normals are what its mesh is shaded with, by default.
  EXPECT_EQ(auto_normals(load_mesh(dir.write("n.off",
                                             "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0.6 0.8\n"
                                             "0 1 0 0 -1 0\n3 0 1 2\n")),
                         true, "n.off")
                .source,
            NormalSource::File);

  const std::string p = (dir / "m.off").string();
  EXPECT_EQ(load_error(dir, "m.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0\n0 1 0 0 0 1\n3 0 1 2\n"),
            p + ":4: vertex 1: expected a normal, three numbers after the position (the file "
                "is NOFF)");
  EXPECT_EQ(
      load_error(dir, "m.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 nan 1\n0 1 0 0 0 1\n3 0 1 2\n"),
      p + ":4: vertex 1: normal is not finite");
  EXPECT_EQ(load_error(dir, "m.off", "4OFF\n3 1 0\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n"),
            p + ":1: '4OFF': four-dimensional (homogeneous) vertices; shadelab reads "
                "three-dimensional OFF ([ST][C][N]OFF)");
  EXPECT_EQ(load_error(dir, "m.off", "nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
            p + ":1: 'nOFF': n-dimensional vertices; shadelab reads three-dimensional OFF "
                "([ST][C][N]OFF)");
  EXPECT_EQ(load_error(dir, "m.off", std::string("OFF BINARY\n\0\0\0\3", 15)),
            p + ":1: binary OFF is not read: write the file as text");
  EXPECT_EQ(load_error(dir, "m.off", "NCOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
            p + ":1: not an OFF file (it must start with 'OFF', or a variant such as 'COFF' or "
                "'NOFF')");
}

TEST(Mesh, FileProblemsAreNamed) {
  test::TempDir dir;
  EXPECT_THROW(load_mesh(dir / "absent.off"), InputError);
  std::filesystem::create_directory(dir / "d.off");
  try {
    load_mesh(dir / "d.off");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
  EXPECT_NE(load_error(dir, "m.xyz", "whatever").find("unsupported mesh format '.xyz'"),
            std::string::npos);
}

TEST(Mesh, DegenerateTrianglesAreSkippedAndCounted) {
  test::TempDir dir;
  // Face 1 repeats a vertex; face 2 is collinear; face 0 is fine.
  const Mesh m = load_mesh(
      dir.write("d.off", "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 0 1\n3 0 1 3\n"));
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.degenerate, 2u);
  EXPECT_EQ(load_error(dir, "all.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n"),
            (dir / "all.off").string() + ": no triangles (all 1 are degenerate)");
}

TEST(Mesh, ObjWithMaterialAndFaceErrors) {
  test::TempDir dir;
  dir.write("m.mtl", "newmtl red\nKa 0.1 0 0\nKd 0.9 0.1 0.1\nKs 0.5 0.5 0.5\nNs 20\n");
  const Mesh m = load_mesh(dir.write(
      "m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n"));
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.polygons[0], m.polygons[1]);
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_FLOAT_EQ(m.materials[0].kd.x, 0.9f);
  EXPECT_FLOAT_EQ(m.materials[0].ns, 20.f);
  EXPECT_EQ(
      load_error(dir, "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
      (dir / "bad.obj").string() + ":4: face 0: index 9 out of range (the mesh has 3 vertices)");
}

TEST(Mesh, PlyAndStlHeadersThatLieAreRefusedBeforeAllocating) {
  test::TempDir dir;
  const std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_EQ(load_error(dir, "big.ply", ply),
            (dir / "big.ply").string() +
                ": the header declares 4000000000 vertex elements, more than the file's " +
                std::to_string(ply.size()) + " bytes can hold");
  std::string stl(84, '\0');
  stl[80] = char(0xff), stl[81] = char(0xff), stl[82] = char(0xff), stl[83] = char(0x7f);
  EXPECT_NE(load_error(dir, "big.stl", stl).find("STL header declares"), std::string::npos);
}

TEST(Mesh, PlyLoadsWithItsNormals) {
  test::TempDir dir;
  const Mesh m = load_mesh(
      dir.write("t.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                "0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"));
  ASSERT_EQ(m.triangles.size(), 1u);
  ASSERT_EQ(m.normals.size(), 3u);
  EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
}

TEST(Mesh, WeldingJoinsIdenticalPositions) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {-0.f, 0, 0}};
  m.triangles = {{0, 1, 2}, {3, 5, 4}};
  m.polygons = {0, 1};
  weld_positions(m);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.triangles[1], glm::uvec3(1, 3, 2));
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// shadelab's own PLY reader (src/mesh/ply.cpp).
std::string ply_header(const std::string& format, const std::string& elements) {
  return "ply\nformat " + format + " 1.0\ncomment made by hand\n" + elements + "end_header\n";
}

template <class T>
void put(std::string& out, T v, bool big_endian) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  if (big_endian) std::reverse(b, b + sizeof v);
  out.append(b, sizeof v);
}

// A quad and a triangle, with extra properties and an element the reader passes over, in every
// format: the same mesh, the quad one polygon of two triangles.
TEST(Mesh, PlyInEveryFormatGivesTheSameMesh) {
  test::TempDir dir;
  const std::string elements =
      "element vertex 5\nproperty double x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement edge 1\nproperty int a\nproperty list uchar int b\n"
      "element face 2\nproperty uchar flags\nproperty list uchar uint vertex_indices\n";
  const float p[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0.5f, -1}};
  std::string ascii = ply_header("ascii", elements);
  for (const auto& v : p) ascii += fmt::format("{} {} {} 255\n", v[0], v[1], v[2]);
  ascii += "7 2 0 1\n1 4 0 1 2 3\n0 3 1 4 2\n";
  std::vector<std::string> files = {ascii};
  for (const bool big : {false, true}) {
    std::string bin = ply_header(big ? "binary_big_endian" : "binary_little_endian", elements);
    for (const auto& v : p) {
      put(bin, double(v[0]), big), put(bin, v[1], big), put(bin, v[2], big);
      put(bin, std::uint8_t(255), big);
    }
    put(bin, std::int32_t(7), big), put(bin, std::uint8_t(2), big);
    put(bin, std::int32_t(0), big), put(bin, std::int32_t(1), big);
    put(bin, std::uint8_t(1), big), put(bin, std::uint8_t(4), big);
    for (std::uint32_t i : {0u, 1u, 2u, 3u}) put(bin, i, big);
    put(bin, std::uint8_t(0), big), put(bin, std::uint8_t(3), big);
    for (std::uint32_t i : {1u, 4u, 2u}) put(bin, i, big);
    files.push_back(bin);
  }
  for (std::size_t f = 0; f < files.size(); ++f) {
    const Mesh m = load_mesh(dir.write(fmt::format("m{}.ply", f), files[f]));
    ASSERT_EQ(m.positions.size(), 5u) << f;
    for (int i = 0; i < 5; ++i) EXPECT_EQ(m.positions[i], glm::vec3(p[i][0], p[i][1], p[i][2]));
    ASSERT_EQ(m.triangles.size(), 3u) << f;
    EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
    EXPECT_EQ(m.triangles[1], glm::uvec3(0, 2, 3));
    EXPECT_EQ(m.triangles[2], glm::uvec3(1, 4, 2));
    EXPECT_EQ(m.polygons, (std::vector<std::uint32_t>{0, 0, 1}));
    EXPECT_TRUE(m.normals.empty());
  }
}

TEST(Mesh, PlyErrorsSayWhere) {
  test::TempDir dir;
  const std::string tri = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string file = (dir / "m.ply").string();
  // In an ASCII body, the line (the header's 10 lines, then a vertex or face a line); in a binary
  // one, the element.
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"),
            file + ":14: face 0: index 9 out of range (the mesh has 3 vertices)");
  // One past the last vertex: the reader's own error, with its line.
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            file + ":14: face 0: index 3 out of range (the mesh has 3 vertices)");
  std::string bin = ply_header("binary_little_endian", tri);
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(bin, v, false);
  put(bin, std::uint8_t(3), false);
  for (int i : {0, 1, -1}) put(bin, std::int32_t(i), false);
  EXPECT_EQ(load_error(dir, "m.ply", bin),
            file + ": face 0: index -1 out of range (the mesh has 3 vertices)");
  EXPECT_EQ(load_error(dir, "m.ply", bin.substr(0, bin.size() - 4)),
            file + ": face 0: a list of 3 values, more than the file has left");
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n"),
            file + ":12: 'x' is not a number");
  // A face's corner count where the header says uchar (as Blender 2.77 once wrote it, a list
  // declared under the vertices).
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 0\n0 1 0\n3.5 0 1 2\n"),
            file + ":14: '3.5' is not an integer (the header gives it an integer type)");
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            file + ":14: face 0: 2 vertices (a face needs 3 to 65536)");
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", tri) + "0 0 0\n1 0 0\n0 1e39 0\n3 0 1 2\n"),
            file + ":13: vertex 2: coordinate is not finite");
  EXPECT_EQ(load_error(dir, "m.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
            file + ":4: the header has no 'end_header'");
  EXPECT_EQ(load_error(dir, "m.ply", "ply\nformat ascii 2.0\nend_header\n"),
            file + ":2: expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
  EXPECT_EQ(load_error(dir, "m.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
            file + ":3: a property before any element");
  EXPECT_EQ(load_error(dir, "m.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\n"
                                     "end_header\n0\n"),
            file + ":4: unknown type 'half'");
  EXPECT_EQ(load_error(dir, "m.ply", ply_header("ascii", "element vertex 1\nproperty float x\n") + "0\n"),
            file + ": the vertex element needs properties x, y and z");
  EXPECT_EQ(load_error(dir, "m.ply", "obj\n"), file + ":1: not a PLY file (it must start with 'ply')");
  // Found by the fuzzer: a header whose last line runs to the end of the file (no '\n' after
  // it) read past the data; and binary bytes on the end_header line were taken as the body.
  std::string unended = ply_header("binary_little_endian", tri);
  unended.pop_back();
  EXPECT_EQ(load_error(dir, "m.ply", unended),
            fmt::format("{}: the header declares 3 vertex elements, more than the file's {} bytes "
                        "can hold",
                        file, unended.size()));
  std::string trailing = ply_header("binary_little_endian", tri);
  trailing.insert(trailing.size() - 1, "\t\xff\xf6");
  EXPECT_EQ(load_error(dir, "m.ply", trailing), file + ":10: expected 'end_header' alone on its line");
}

// A header line PLY does not know (Blender 2.4 wrote its note without 'comment') is skipped with
// a warning that says where; the mesh is read as if it were a comment.
TEST(Mesh, AnUnknownPlyHeaderLineIsSkippedWithAWarning) {
  test::TempDir dir;
  const std::string tri = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const Mesh m = load_mesh(dir.write(
      "m.ply", "ply\nformat ascii 1.0\nCreated by Blender3D 247 - www.blender.org\n" + tri +
                   "end_header\n" + body));
  EXPECT_EQ(m.triangles.size(), 1u);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_EQ(m.warnings[0], (dir / "m.ply").string() +
                               ":3: 'Created by Blender3D 247…' is not a PLY header line: skipped");
  const Mesh short_note = load_mesh(dir.write(
      "n.ply", "ply\nformat ascii 1.0\nnote\n" + tri + "end_header\n" + body));
  ASSERT_EQ(short_note.warnings.size(), 1u);
  EXPECT_EQ(short_note.warnings[0],
            (dir / "n.ply").string() + ":3: 'note' is not a PLY header line: skipped");
  const Mesh clean = load_mesh(dir.write("c.ply", ply_header("ascii", tri) + body));
  EXPECT_TRUE(clean.warnings.empty());
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// An OFF file over the parallel size is read a piece a thread: each piece's lines are counted
// first, so that it knows which of its lines are vertices and which faces. The mesh is the one
// read in one piece, and an error deep in the file (or the file ending early) names the line,
// vertex or face the reader in one piece names.
TEST(Mesh, AnOffFileReadInPiecesIsTheFileReadWhole) {
  const int n = 300;  // a grid of n × n quads, with comments and blank lines between: ~3 MB
  std::string off = fmt::format("OFF\n# a grid\n{} {} 0\n", (n + 1) * (n + 1), n * n);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x)
      off += fmt::format("{} {} {}{}\n", x, y, (x * y) % 7, x % 50 == 0 ? "\n# a row\n" : "");
  const std::size_t faces_at = off.size();
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x;
      off += fmt::format("4 {} {} {} {}\n", a, a + 1, a + n + 2, a + n + 1);
    }
  ASSERT_GT(off.size(), std::size_t(2) << 20);
  const int previous = omp_get_max_threads();
  const auto read = [&](int threads, const std::string& text) {
    omp_set_num_threads(threads);
    Mesh m = detail::read_off(text, "g.off");
    omp_set_num_threads(previous);
    return m;
  };
  const auto error = [&](int threads, const std::string& text) {
    omp_set_num_threads(threads);
    std::string what = "no error";
    try {
      detail::read_off(text, "g.off");
    } catch (const InputError& e) {
      what = e.what();
    }
    omp_set_num_threads(previous);
    return what;
  };
  const Mesh whole = read(1, off), pieces = read(3, off);
  ASSERT_EQ(whole.triangles.size(), std::size_t(2 * n * n));
  EXPECT_EQ(whole.positions, pieces.positions);
  EXPECT_EQ(whole.triangles, pieces.triangles);
  EXPECT_EQ(whole.polygons, pieces.polygons);
  EXPECT_EQ(whole.positions[std::size_t(n + 2)], glm::vec3(1, 1, 1));
  // The same grid as NOFF, each vertex's normal after its position: read in pieces as whole.
  std::string noff = fmt::format("NOFF\n{} {} 0\n", (n + 1) * (n + 1), n * n);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) noff += fmt::format("{} {} 0 0 {} 1\n", x, y, x % 3);
  noff += off.substr(faces_at);
  const Mesh normals_whole = read(1, noff), normals_pieces = read(3, noff);
  ASSERT_EQ(normals_whole.normals.size(), std::size_t((n + 1) * (n + 1)));
  EXPECT_EQ(normals_whole.normals, normals_pieces.normals);
  EXPECT_EQ(normals_whole.triangles, normals_pieces.triangles);
  EXPECT_EQ(normals_pieces.normals[std::size_t(n + 3)], glm::vec3(0, 2, 1));
  // The next-to-last face given an index out of range; a vertex deep in the file spoiled; the
  // file cut short.
  std::string bad_face = off;
  const std::size_t last = bad_face.rfind("\n4 ") + 1;
  const std::size_t before = bad_face.rfind("\n4 ", last - 2) + 1;
  bad_face.replace(before, last - before, "4 0 1 2 999999999\n");
  std::string bad_vertex = off;
  bad_vertex.replace(bad_vertex.find("\n200 200 "), 9, "\n200 x00 ");
  // Cut after half the faces (a file still large enough for its header's counts).
  const std::string short_file = off.substr(0, off.find('\n', faces_at + (off.size() - faces_at) / 2) + 1);
  const auto kept = std::count(short_file.begin() + std::ptrdiff_t(faces_at), short_file.end(), '\n');
  for (const std::string* text : {&std::as_const(bad_face), &std::as_const(bad_vertex), &short_file}) {
    const std::string one = error(1, *text);
    EXPECT_NE(one, "no error");
    EXPECT_EQ(error(3, *text), one);
  }
  EXPECT_NE(error(3, bad_face).find(fmt::format(": face {}: index 999999999 out of range", n * n - 2)),
            std::string::npos)
      << error(3, bad_face);
  EXPECT_NE(error(3, bad_vertex).find(": vertex 60400: expected three numbers"), std::string::npos)
      << error(3, bad_vertex);
  EXPECT_NE(error(3, short_file).find(fmt::format("file ends after {} of {} faces", kept, n * n)),
            std::string::npos)
      << error(3, short_file);
}

}  // namespace
}  // namespace shadelab
