// shadelab: renders still images of triangle scenes on the CPU. See README.md.
#include <cstdio>
#include <new>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "shadelab/error.h"
#include "shadelab/scene.h"

namespace {

using shadelab::cli::SceneOverrides;

const CLI::Validator kSquareSpp(
    [](std::string& value) -> std::string {
      try {
        std::size_t used = 0;
        const long long v = std::stoll(value, &used);
        if (used == value.size() && !shadelab::spp_problem(v)) return "";
      } catch (const std::exception&) {
      }
      return "must be a perfect square from 1 to 256 (1, 4, 9, 16, …), not '" + value + "'";
    },
    "SQUARE");

void add_scene_flags(CLI::App* cmd, SceneOverrides& o) {
  cmd->add_option("--core", o.core, "Core: raycast or scanline")->check(CLI::IsMember({"raycast", "scanline"}));
  cmd->add_option("--shading", o.shading, "Shading: flat, gouraud or phong")
      ->check(CLI::IsMember({"flat", "gouraud", "phong"}));
  cmd->add_option("--specular", o.specular, "Specular term: phong or blinn")
      ->check(CLI::IsMember({"phong", "blinn"}));
  cmd->add_option("--interp", o.interp, "Scanline interpolation: perspective or screen")
      ->check(CLI::IsMember({"perspective", "screen"}));
  cmd->add_option("--width", o.width, "Image width in pixels")->check(CLI::Range(1, shadelab::kMaxImageSide));
  cmd->add_option("--height", o.height, "Image height in pixels")->check(CLI::Range(1, shadelab::kMaxImageSide));
  cmd->add_option("--spp", o.spp, "Samples per pixel: a square k² up to 256")->check(kSquareSpp);
  cmd->add_option("--threads", o.threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"shadelab: still images of triangle scenes on the CPU, by ray casting (Embree) and "
               "by scan conversion, shaded flat, Gouraud or Phong.\n"
               "Exit codes: 0 done, 2 invalid input or usage, 3 failure while running."};
  app.require_subcommand(1);

  shadelab::cli::RenderArgs render;
  CLI::App* render_cmd = app.add_subcommand("render", "Render a scene to an image");
  render_cmd->add_option("scene", render.scene, "Scene file (TOML); none: the built-in default scene");
  render_cmd->add_option("-o,--output", render.output,
                         "Output image; format by extension: .png .exr .tif .jpg (default out.png)");
  add_scene_flags(render_cmd, render.overrides);
  render_cmd->add_flag("-q,--quiet", render.quiet, "Print nothing but errors");
  render_cmd->add_option("--stats", render.stats, "Write timings and counts to this JSON file");

  std::string info_scene;
  CLI::App* info_cmd = app.add_subcommand("info", "Describe a scene: objects, triangles, lights, bounds, warnings");
  info_cmd->add_option("scene", info_scene, "Scene file (TOML); none: the built-in default scene");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return shadelab::kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return shadelab::kExitOk;
  } catch (const CLI::ParseError& e) {
    // CLI11 prints help for a subcommand's --help through CallForHelp thrown by that subcommand.
    if (e.get_exit_code() == 0) {
      std::fputs(app.help().c_str(), stdout);
      return shadelab::kExitOk;
    }
    std::string what = e.what();
    for (char& c : what) if (c == '\n') c = ' ';
    fmt::print(stderr, "shadelab: error: {} (see shadelab --help)\n", what);
    return shadelab::kExitBadInput;
  }

  try {
    if (*render_cmd) return shadelab::cli::run_render(render);
    if (*info_cmd) return shadelab::cli::run_info(info_scene);
  } catch (const shadelab::InputError& e) {
    fmt::print(stderr, "shadelab: error: {}\n", e.what());
    return shadelab::kExitBadInput;
  } catch (const shadelab::RunError& e) {
    fmt::print(stderr, "shadelab: error: {}\n", e.what());
    return shadelab::kExitRunFailure;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "shadelab: error: out of memory\n");
    return shadelab::kExitRunFailure;
  } catch (const std::exception& e) {
    fmt::print(stderr, "shadelab: error: {}\n", e.what());
    return shadelab::kExitRunFailure;
  }
  return shadelab::kExitBadInput;
}
