// The OBJ and MTL readers (src/mesh/obj.cpp): every corner form, relative indices, materials and
// their textures, a located error for every defect, and a file cut into pieces read as a whole.
#include <omp.h>

#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "shadelab/error.h"
#include "shadelab/mesh.h"
#include "util.h"

namespace shadelab {
namespace {

std::string obj_error(const test::TempDir& dir, const std::string& text) {
  return test::mesh_error(dir.write("m.obj", text));
}

// A square of two triangles in every corner form, indexed forwards and backwards: positions,
// normals (every corner has one) and texture coordinates (a material is textured) as written.
TEST(Obj, EveryCornerFormAndRelativeIndices) {
  test::TempDir dir;
  dir.write("m.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd -s 1 1 1 -o 0.5 0.5 -clamp on my texture.png\n");
  const std::string obj =
      "mtllib m.mtl\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1 0\n"
      "vn 0 0 1\nvn 0 0 1\n"
      "usemtl tex\n"
      "f 1/1/1 2/2/1 3/3/2\n"
      "f -4/-4/-2 -2/-2/-1 -1/-1/-1\n";
  const Mesh m = detail::read_obj(obj, "m.obj", dir.path());
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.positions.size(), m.normals.size());
  ASSERT_EQ(m.positions.size(), m.uvs.size());
  for (std::size_t t = 0; t < 2; ++t)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t i = m.triangles[t][j];
      // Each corner's texture coordinate is its position's x and y, as written.
      EXPECT_EQ(m.uvs[i], glm::vec2(m.positions[i].x, m.positions[i].y)) << t << " " << j;
      EXPECT_EQ(m.normals[i], glm::vec3(0, 0, 1));
    }
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.material_names[0], "tex");
  ASSERT_EQ(m.texture_files.size(), 1u);
  EXPECT_EQ(m.texture_files[0], (dir.path() / "my texture.png").lexically_normal().string());
  EXPECT_EQ(m.material_of, (std::vector<std::uint32_t>{0, 0}));

  // Without a texture the coordinates are not kept; a corner without a normal drops them all.
  const Mesh plain = detail::read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                                      "f 1/1/1 2//1 3\n",
                                      "plain.obj", dir.path());
  EXPECT_TRUE(plain.uvs.empty());
  EXPECT_TRUE(plain.normals.empty());
  EXPECT_EQ(plain.positions.size(), 3u);
}

TEST(Obj, EveryDefectIsLocated) {
  test::TempDir dir;
  const std::string m = (dir.path() / "m.obj").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"v 0 0\n", ":1: v: expected x y z (and w, or r g b)"},
      {"v 0 0 zero\n", ":1: v: 'zero' is not a number"},
      {"v 1 2 3.1+e2\n", ":1: v: '3.1+e2' is not a number"},  // assimp's number_formats.obj
      {"v 0 0 0\nvn 0 1\n", ":2: vn: expected x y z"},
      {"vt\n", ":1: vt: expected u (v (w))"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ":4: f: 2 corners (a face needs 3 to 65536)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n",
       ":4: f: '0' is not a corner (v, v/t, v//n or v/t/n, each a nonzero index)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/x\n",
       ":4: f: '3/x' is not a corner (v, v/t, v//n or v/t/n, each a nonzero index)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3//\n",
       ":4: f: '3//' is not a corner (v, v/t, v//n or v/t/n, each a nonzero index)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
       ":5: face 1: index 9 out of range (the mesh has 3 vertices)"},
      // A negative index counts back from the vertices read before its face.
      {"v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n",
       ":3: face 0: index -3 out of range (the mesh has 3 vertices)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
       ":5: face 0: texture index 2 out of range (the mesh has 1 texture coordinates)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n",
       ":4: face 0: normal index 1 out of range (the mesh has 0 normals)"},
      {"\xFE\xFF\0v", ": a UTF-16 file; an OBJ file is ASCII or UTF-8 text (save it as UTF-8)"},
      {"mtllib\n", ":1: mtllib: expected a file"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
       ": no triangles: 3 vertices and no faces (points or lines, not a surface)"},
  };
  for (const auto& [text, error] : cases) {
    SCOPED_TRACE(text);
    EXPECT_EQ(obj_error(dir, text), m + error);
  }
}

TEST(Obj, MaterialLibraryDefectsAreLocated) {
  test::TempDir dir;
  const std::string mtl = (dir.path() / "m.mtl").string();
  const std::string obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"Kd 1 1 1\n", ":1: Kd before any newmtl"},
      {"newmtl a\nKd 1 1\n", ":2: Kd: expected r g b (or one grey)"},
      {"newmtl a\nKs red\n", ":2: Ks: 'red' is not a number"},
      {"newmtl a\nNs\n", ":2: Ns: expected an exponent"},
      {"newmtl a\nmap_Kd -s 1 1 1\n", ":2: map_Kd: expected a file"},
  };
  for (const auto& [text, error] : cases) {
    SCOPED_TRACE(text);
    dir.write("m.mtl", text);
    EXPECT_EQ(obj_error(dir, obj), mtl + error);
  }
  // Values load_mesh holds every material to.
  dir.write("m.mtl", "newmtl a\nNs -1\n");
  EXPECT_EQ(obj_error(dir, obj), (dir.path() / "m.obj").string() +
                                     ": material 0: the exponent must be finite and ≥ 0, not -1");
}

// What the reader cannot use is a warning with its line, once a kind; the model still loads.
TEST(Obj, WhatIsSkippedIsAWarningWithItsLine) {
  test::TempDir dir;
  dir.write("m.mtl", "newmtl a\nKa 0.5\nKd spectral 400.spd\nillum 2\nd 0.5\nmap_Bump b.png\n");
  const Mesh m = detail::read_obj(
      "mtllib m.mtl\nmtllib gone.mtl\no thing\ng part\ns 1\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "curv 0 1 1 2\ncurv 0 1 2 3\nfrobnicate 3\nusemtl a\nf 1 2 3\nusemtl b\nf 3 2 1\n"
      "l 1 2\np 1\n",
      "m.obj", dir.path());
  const std::string mtl = (dir.path() / "m.mtl").string();
  EXPECT_EQ(m.warnings,
            (std::vector<std::string>{
                "m.obj:9: 'curv' is free-form geometry, which shadelab does not tessellate: skipped",
                "m.obj:11: 'frobnicate' is not an OBJ statement shadelab reads: skipped",
                mtl + ":3: Kd spectral is not an RGB colour: skipped",
                "m.obj:2: its material library gone.mtl is missing: the model renders with the "
                "default material",
                "m.obj:14: usemtl b: no material library of the file defines it: its faces have "
                "the default material"}));
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].ka, glm::vec3(0.5f));  // one number: a grey
  EXPECT_EQ(m.materials[0].kd, glm::vec3(0.6f));  // unset: Assimp's default, as before
  EXPECT_EQ(m.materials[0].ks, glm::vec3(0.f));
  EXPECT_EQ(m.material_of, (std::vector<std::uint32_t>{0, ~0u}));
  EXPECT_TRUE(m.texture_files.empty());
}

// What exporters write that the format's letter does not say: a UTF-8 byte-order mark, an empty
// usemtl (the default material), a usemtl with no library in the file (a label: no warning).
TEST(Obj, WhatExportersWriteIsRead) {
  test::TempDir dir;
  const Mesh m = detail::read_obj("\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl Default\nf 1 2 3\n"
                                  "usemtl\nf 3 2 1\n",
                                  "m.obj", dir.path());
  EXPECT_EQ(m.positions.size(), 3u);
  EXPECT_EQ(m.triangles.size(), 2u);
  EXPECT_TRUE(m.warnings.empty()) << m.warnings[0];
  EXPECT_TRUE(m.material_of.empty());
  dir.write("m.mtl", "newmtl a\nKd 1 0 0\n");
  const Mesh lib = detail::read_obj("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n"
                                    "usemtl\nf 3 2 1\n",
                                    "m.obj", dir.path());
  EXPECT_EQ(lib.material_of, (std::vector<std::uint32_t>{0, ~0u}));
  EXPECT_TRUE(lib.warnings.empty()) << lib.warnings[0];
  // Blender's material of no name, named so by newmtl and usemtl alike.
  dir.write("e.mtl", "newmtl \nKd 0.25 0.5 1\n");
  const Mesh empty = detail::read_obj("mtllib e.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl \nf 1 2 3\n",
                                      "e.obj", dir.path());
  ASSERT_EQ(empty.material_of, (std::vector<std::uint32_t>{0}));
  EXPECT_EQ(empty.materials[0].kd, glm::vec3(0.25f, 0.5f, 1.f));
}

// A file over the parallel size is cut at line ends into a piece a thread; the pieces' counts
// place each one's relative indices and line numbers. The mesh is the one read in one piece, and
// an error far into the file names its line — with a line continued across a cut, too.
TEST(Obj, AFileReadInPiecesIsTheFileReadWhole) {
  test::TempDir dir;
  dir.write("g.mtl", "newmtl a\nmap_Kd a.png\nnewmtl b\nKd 1 0 0\n");
  const int n = 400;  // a grid of n × n quads: some 10 MB
  // The material named at the top holds for the faces of every piece until the next usemtl.
  std::string obj = "# a grid\nmtllib g.mtl\nusemtl a\n";
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x)
      obj += fmt::format("v {} {} {}\\\n\nvt {} {}\nvn 0 0 1\n", x, y, (x * y) % 7, x, y);
  // The continuations above leave a blank line after each vertex: four lines a vertex.
  for (int y = 0; y < n; ++y) {
    if (y == n - 3) obj += "usemtl b\n";
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x + 1, m = (n + 1) * (n + 1);
      if ((x + y) % 2)
        obj += fmt::format("f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2} {3}/{3}/{3}\n", a, a + 1,
                           a + n + 2, a + n + 1);
      else  // relative: from the last vertex read (all of them)
        obj += fmt::format("f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2} {3}/{3}/{3}\n", a - m - 1,
                           a - m, a + n + 1 - m, a + n - m);
    }
  }
  ASSERT_GT(obj.size(), std::size_t(4) << 20);
  const int previous = omp_get_max_threads();
  omp_set_num_threads(1);
  const Mesh whole = detail::read_obj(obj, "g.obj", dir.path());
  omp_set_num_threads(3);
  const Mesh pieces = detail::read_obj(obj, "g.obj", dir.path());
  omp_set_num_threads(previous);
  ASSERT_EQ(whole.triangles.size(), std::size_t(2 * n * n));
  EXPECT_EQ(whole.positions, pieces.positions);
  EXPECT_EQ(whole.uvs, pieces.uvs);
  EXPECT_EQ(whole.normals, pieces.normals);
  EXPECT_EQ(whole.triangles, pieces.triangles);
  EXPECT_EQ(whole.polygons, pieces.polygons);
  EXPECT_EQ(whole.material_of, pieces.material_of);
  // And the whole is what the file says: material a up to the last three rows, then b.
  std::vector<std::uint32_t> materials(2 * std::size_t(n) * (n - 3), 0);
  materials.resize(2 * std::size_t(n) * n, 1);
  EXPECT_EQ(whole.material_of, materials);
  for (std::size_t i = 0; i < whole.positions.size(); ++i)
    ASSERT_EQ(whole.uvs[i], glm::vec2(whole.positions[i].x, whole.positions[i].y)) << i;

  // The last face's index made out of range: its line is 3 + 4 (n + 1)² + n² + 1 (three lines
  // of head, four lines a vertex, a line a face, and the second usemtl).
  std::string bad = obj;
  bad.insert(bad.rfind("f "), "f 1 2 99999999\n");
  const std::size_t line = 3 + 4 * std::size_t(n + 1) * (n + 1) + std::size_t(n) * n + 1;
  for (const int threads : {1, 3}) {
    omp_set_num_threads(threads);
    try {
      detail::read_obj(bad, "g.obj", dir.path());
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                fmt::format("g.obj:{}: face {}: index 99999999 out of range (the mesh has {} "
                            "vertices)",
                            line, n * n - 1, (n + 1) * (n + 1)));
    }
  }
  omp_set_num_threads(previous);
}

}  // namespace
}  // namespace shadelab
