// Mesh files: the OFF reader's exact errors, Assimp's formats, welding and degenerate faces.
#include <gtest/gtest.h>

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

TEST(Mesh, OffErrorsNameTheLineAndFace) {
  test::TempDir dir;
  const std::string p = (dir / "m.off").string();
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"),
            p + ":6: face 0: index 9 out of range (the mesh has 3 vertices)");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
            p + ":4: vertex 1: coordinate is not finite");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n"),
            p + ":4: vertex 1: coordinate is not finite");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"), p + ": no triangles");
  const std::string liar = "OFF\n1000000000 5 0\n0 0 0\n";
  EXPECT_EQ(load_error(dir, "m.off", liar),
            p + ":2: header declares 1000000000 vertices and 5 faces, more than the file's " +
                std::to_string(liar.size()) + " bytes can hold");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n# the size is not what is short\n"),
            p + ":5: file ends after 2 of 3 vertices");
  EXPECT_EQ(load_error(dir, "m.off", "PLY\n"),
            p + ":1: not an OFF file (it must start with 'OFF')");
  EXPECT_EQ(load_error(dir, "m.off", ""), p + ": empty file");
  EXPECT_EQ(load_error(dir, "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            p + ":6: face 0: 2 vertices (a face needs 3 to 65536)");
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

TEST(Mesh, ObjThroughAssimpWithMaterialAndFaceErrors) {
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
  EXPECT_NE(load_error(dir, "big.ply", ply).find("more elements than the file"), std::string::npos);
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
