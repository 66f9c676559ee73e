// Renders a scene with the installed library and checks one pixel against the model in closed
// form: a sphere lit head-on by a directional light, flat-free Phong, no specular; the pixel at
// the image's centre sees the point nearest the eye, whose normal faces the light, so its colour
// is ka·Ia + kd·1. Writes the image to argv[1]. Exit 0 when the pixel is right.
#include <cmath>
#include <cstdio>

// Every installed header, so that each is seen to build alone against the package.
#include "shadelab/allocator.h"
#include "shadelab/camera.h"
#include "shadelab/compare.h"
#include "shadelab/error.h"
#include "shadelab/image.h"
#include "shadelab/material.h"
#include "shadelab/mesh.h"
#include "shadelab/names.h"
#include "shadelab/normals.h"
#include "shadelab/prepare.h"
#include "shadelab/render.h"
#include "shadelab/scene.h"
#include "shadelab/shapes.h"
#include "shadelab/texture.h"
#include "shadelab/transform.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const shadelab::SceneFile scene = shadelab::parse_scene(
      "ambient = [0.1, 0.1, 0.1]\n[image]\nwidth = 65\nheight = 65\n[camera]\neye = [0, 0, 4]\n"
      "[materials.m]\nka = [1, 0.5, 0.25]\nkd = [0.5, 0.25, 0.125]\nks = [0, 0, 0]\n"
      "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n"
      "[[objects]]\nshape = \"sphere\"\nstacks = 64\nslices = 128\nmaterial = \"m\"\n"
      "normals = \"exact\"\n",
      "consumer.toml", ".");
  const shadelab::PreparedScene ps = shadelab::prepare(scene);
  const shadelab::Frame frame = shadelab::render_frame(ps, shadelab::FrameOptions{});
  shadelab::write_image(frame.image, argv[1]);
  const glm::vec3 c = frame.image.at(32, 32);
  const glm::vec3 want(0.1f * 1.f + 0.5f, 0.1f * 0.5f + 0.25f, 0.1f * 0.25f + 0.125f);
  std::printf("centre (%g, %g, %g), want (%g, %g, %g)\n", c.x, c.y, c.z, want.x, want.y, want.z);
  return glm::length(c - want) < 1e-3f ? 0 : 1;
}
