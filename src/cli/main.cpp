// shadelab: renders still images of triangle scenes on the CPU. See README.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "base/words.h"
#include "cores/registry.h"
#include "commands.h"
#include "app/rules.h"
#include "base/parallel.h"
#include "image/output.h"
#include "app/ranks.h"
#include "shadelab/error.h"
#include "shadelab/names.h"
#include "revision.h"
#include "shadelab/scene.h"

namespace {

using shadelab::app::SceneOverrides;
namespace cli = shadelab::cli;

// Prints a failure as one line and ends the process with `code`. Under mpirun no rank may be
// left waiting: a rank that fails before the ranks' last checkpoint joins it with its error, so
// that every rank ends with the first failing rank's message (printed once, by rank 0); after it,
// the failing rank prints its message and ends them all. `agreed`: the ranks know the failure.
int report_failure(std::string error, int code, bool agreed) {
  namespace cli = shadelab::cli;
  const shadelab::app::Ranks& r = shadelab::app::ranks();
  if (r.size > 1 && !agreed) {
    if (shadelab::app::past_last_checkpoint()) {
      fmt::print(stderr, "shadelab: error: rank {}: {}\n", r.rank, error);
      std::fflush(stderr);
      shadelab::app::abort_ranks(code);
    }
    try {
      shadelab::app::agree({}, true, error, code);
    } catch (const shadelab::app::AgreedFailure& f) {
      error = shadelab::printable(f.message), code = f.code;
    }
  }
  if (r.root()) fmt::print(stderr, "shadelab: error: {}\n", error);
  shadelab::app::stop_ranks();
  return code;
}

// A CLI11 validator of one of the commands' rules (rules.h): an integer, held to `rule`.
template <class Rule>
CLI::Validator integer_rule(Rule rule, const char* kind) {
  return CLI::Validator(
      [rule](std::string& value) -> std::string {
        long long v = 0;
        try {
          std::size_t used = 0;
          v = std::stoll(value, &used);
          if (used != value.size()) return fmt::format("must be an integer, not '{}'", value);
        } catch (const std::exception&) {
          return fmt::format("must be an integer, not '{}'", value);
        }
        const std::string why = rule(v);
        return why.empty() ? "" : fmt::format("{}, not '{}'", why, value);
      },
      kind);
}
CLI::Validator in_range(shadelab::app::IntRange r) {
  return integer_rule([r](long long v) { return shadelab::app::range_problem(v, r); }, "INT");
}
// --width and --height: a side in pixels; a size given whole ("800x600") is told how to give it.
CLI::Validator image_side() {
  const CLI::Validator side = in_range(shadelab::app::kImageSideRange);
  return CLI::Validator(
      [side](std::string& value) -> std::string {
        const std::size_t x = value.find_first_of("xX");
        const auto digits = [](const std::string& s) {
          return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
        };
        if (x != std::string::npos && digits(value.substr(0, x)) && digits(value.substr(x + 1)))
          return fmt::format("one side in pixels, not '{}': give the size as --width {} --height {}",
                             value, value.substr(0, x), value.substr(x + 1));
        return side(value);
      },
      "INT");
}
const CLI::Validator kSquareSpp = integer_rule(shadelab::app::spp_rule, "SQUARE");
// One of `choices`, in the commands' words (rules.h).
CLI::Validator one_of(std::vector<std::string> choices) {
  return CLI::Validator(
      [choices](std::string& value) -> std::string {
        return shadelab::app::choice_refusal(value, choices);
      },
      "NAME");
}

// A list, as arguments split at commas here ("4,8" or "4 8"): an empty item is refused on its own
// ("--tessellation ',,'" would otherwise leave CLI11 taking the next argument as the list), and
// each item is held to `check`. Given, the list replaces the default. `example`: a list of real
// values, for the help.
template <class T>
void add_list(CLI::App* cmd, const std::string& name, std::vector<T>& out,
              const std::string& help, const CLI::Validator& check, const std::string& example) {
  const auto items = [](const std::string& text) {
    std::vector<std::string> parts;
    std::size_t at = 0;
    for (std::size_t comma; (comma = text.find(',', at)) != std::string::npos; at = comma + 1)
      parts.push_back(text.substr(at, comma - at));
    parts.push_back(text.substr(at));
    return parts;
  };
  cmd->add_option_function<std::vector<std::string>>(
         name,
         [&out, items](const std::vector<std::string>& texts) {
           out.clear();
           for (const std::string& text : texts)
             for (const std::string& item : items(text)) {
               if constexpr (std::is_same_v<T, std::string>)
                 out.push_back(item);
               else
                 out.push_back(T(std::stoll(item)));
             }
         },
         fmt::format("{} (a list, e.g. {}: commas or spaces between)", help, example))
      ->check(CLI::Validator(
          [check, items](std::string& text) -> std::string {
            for (std::string item : items(text)) {
              if (item.empty())
                return fmt::format("'{}' has an empty item: give values separated by commas",
                                   text);
              if (std::string why = check(item); !why.empty()) return why;
            }
            return "";
          },
          check.get_description()));
}

// A finite number in [lo, hi] (NaN and ±inf refused; CLI11's ranges let NaN through), by the
// commands' rule (rules.h).
template <class Rule>
CLI::Validator number_rule(Rule rule) {
  return CLI::Validator(
      [rule](std::string& value) -> std::string {
        const std::string why = rule(shadelab::app::parse_number(value));
        return why.empty() ? "" : fmt::format("{}, not '{}'", why, value);
      },
      "NUMBER");
}
CLI::Validator finite_number(double lo, double hi) {
  return number_rule([lo, hi](double v) { return shadelab::app::number_problem(v, lo, hi); });
}

const std::vector<std::string> kCores = shadelab::names_of<shadelab::Core>();

// The image's size and a fitted camera's view (model files, [camera] fit = true): the camera
// is fitted after them, at the final size.
void add_size_and_view_flags(CLI::App* cmd, SceneOverrides& o) {
  cmd->add_option("--width", o.width, "Image width in pixels")->check(image_side());
  cmd->add_option("--height", o.height, "Image height in pixels")->check(image_side());
  cmd->add_option("--azimuth", o.azimuth,
                  "A fitted camera turned round the model's centre about its up axis, degrees "
                  "from the front towards the right (default 21.8: the model view)")
      ->check(finite_number(-360.0, 360.0));
  cmd->add_option("--elevation", o.elevation,
                  "A fitted camera raised above the model's horizon, degrees (default 15.6)")
      ->check(finite_number(-89.9, 89.9));
  cmd->add_option("--up", o.up, "The model's up axis: +y (default), -y, +z (CAD, scans), -z, +x, -x")
      ->check(one_of(shadelab::app::kUpAxes));
  cmd->add_option_function<std::string>(
         "--background",
         [&o](const std::string& text) { o.background = shadelab::app::parse_background(text); },
         "Background colour R,G,B in sRGB, each 0 to 1, as a colour picker gives it (0.2,0.2,0.2: "
         "a mid-dark grey)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            try {
              shadelab::app::check_background(shadelab::app::parse_background(text), text);
            } catch (const shadelab::InputError& e) {
              const std::string what = e.what();
              return what.substr(what.find(": ") + 2);  // CLI11 names the flag
            }
            return "";
          },
          "R,G,B"));
  cmd->add_option("--normals", o.normals,
                  "A mesh's normals (a model file's, a scene's mesh objects): average (the notes' "
                  "rule), area, angle, file (the file's own) or auto (the default: the file's, "
                  "else averaged within a 75° crease)")
      ->check(one_of(shadelab::app::normal_names()));
  cmd->add_option("--crease", o.crease,
                  "A mesh's crease angle, degrees 0 to 180: faces that meet at a sharper angle are "
                  "not smoothed together (180: everything smooth)")
      ->check(finite_number(0.0, 180.0));
  cmd->add_flag("--strict", o.strict,
                "A warning (a texture or material library that cannot be read) is an error, "
                "exit 2");
}

// Shadows: which lights cast them, the ground they fall on, the scanline core's maps.
void add_shadow_flags(CLI::App* cmd, SceneOverrides& o) {
  cmd->add_flag("--shadows", o.shadows,
                "Lights cast shadows: a model's key light, or every light of a scene");
  cmd->add_flag("--ground", o.ground,
                "A ground plane under a fitted model (a model file, or [camera] fit = true), for "
                "its shadow to fall on");
  cmd->add_option("--shadow-map", o.shadow_map,
                  fmt::format("The scanline core's shadow maps: texels a side of each face, {} "
                              "to {} (default 2048)",
                              shadelab::kMinShadowMap, shadelab::kMaxShadowMap))
      ->check(in_range(shadelab::app::kShadowMapRange));
}

void add_scene_flags(CLI::App* cmd, SceneOverrides& o, bool with_core) {
  if (with_core)
    cmd->add_option("--core", o.core,
                    "Core: raycast, scanline, or reference (the true surfaces of analytic shapes)")
        ->check(one_of(kCores));
  cmd->add_option("--shading", o.shading, "Shading: flat, gouraud or phong")
      ->check(one_of(shadelab::names_of<shadelab::ShadingMode>()));
  cmd->add_option("--specular", o.specular, "Specular term: phong or blinn")
      ->check(one_of(shadelab::names_of<shadelab::SpecularModel>()));
  cmd->add_option("--interp", o.interp, "Scanline interpolation: perspective or screen")
      ->check(one_of(shadelab::names_of<shadelab::Interp>()));
  cmd->add_option("--bvh-quality", o.bvh_quality,
                  "Ray-cast BVH build quality: auto (high below 2^18 triangles, else medium), "
                  "low, medium or high; compact (smaller, faster to build) below 16 rays a "
                  "triangle")
      ->check(one_of(shadelab::names_of<shadelab::BvhQuality>()));
  add_size_and_view_flags(cmd, o);
  cmd->add_option("--spp", o.spp, "Samples per pixel: a square k² up to 256")->check(kSquareSpp);
  cmd->add_option("--threads", o.threads, "Threads (0: all cores)")->check(in_range(shadelab::app::kThreadsRange));
  add_shadow_flags(cmd, o);
}

constexpr const char* kSceneHelp =
    "Scene file (TOML), or a model file (.obj .ply .stl .off .gltf .glb: framed and lit by a "
    "rig); none: the built-in default scene";

CLI::App* add_render(CLI::App& app, shadelab::cli::RenderArgs& render) {
  CLI::App* render_cmd = app.add_subcommand("render", "Render a scene to an image");
  render_cmd->add_option("scene", render.scene,
                         kSceneHelp);
  render_cmd->add_option(
      "-o,--output", render.output,
      "Output image; format by extension: .png .exr .tif .jpg (default out.png)");
  add_scene_flags(render_cmd, render.overrides, true);
  render_cmd->add_flag("-q,--quiet", render.quiet, "Print nothing but errors");
  render_cmd->add_option("--stats", render.stats, "Write timings and counts to this JSON file");
  render_cmd
      ->add_option("--repeat", render.repeat,
                   "Render N frames of the prepared scene; frame 1 is a warm-up and the median "
                   "of frames 2…N is the render time (default 1: a single still)")
      ->check(in_range(shadelab::app::kRepeatRange));
  render_cmd->add_option("--frames", render.frames,
                         "Frames A:B (or A) of an animated scene, numbered from 0 (default: all); "
                         "-o then needs a frame number field, e.g. frame_%04d.png");
  render_cmd
      ->add_option("--bvh-update", render.bvh_update,
                   "A sequence's ray-cast BVH from frame to frame: rebuild (the default, "
                   "measured the faster) or refit (while the triangles stay the same)")
      ->check(one_of({"refit", "rebuild"}));
  render_cmd
      ->add_option("--distribute", render.distribute,
                   "Under mpirun, what the ranks share of a still: tiles (the default: each "
                   "renders its tiles of the whole scene) or objects (each loads and renders "
                   "its share of the objects, balanced by triangles, and the images are "
                   "composited by depth)")
      ->check(one_of({"tiles", "objects"}));
  render_cmd
      ->add_option("--png-compression", render.png_compression,
                   fmt::format("zlib level of a PNG output, 0 (stored) to 9 (smallest) "
                               "(default {}, the fastest measured)",
                               shadelab::WriteOptions::kDefaultPngCompression))
      ->check(CLI::Range(0, 9));

  return render_cmd;
}

CLI::App* add_compare(CLI::App& app, shadelab::cli::CompareArgs& compare) {
  CLI::App* compare_cmd = app.add_subcommand(
      "compare",
      "Render a scene with two cores and hold the images against each other. Exit 0 when at most "
      "--failpercent % of pixels differ by more than --fail, 1 when more, 2 on bad input");
  compare_cmd->add_option("scene", compare.scene,
                          kSceneHelp);
  compare_cmd->add_option("--a", compare.options.a, "First core (default raycast)")
      ->check(one_of(kCores));
  compare_cmd->add_option("--b", compare.options.b, "Second core (default scanline)")
      ->check(one_of(kCores));
  add_scene_flags(compare_cmd, compare.overrides, false);
  compare_cmd->add_option("-o,--output", compare.output,
                          "Write a heat map of the per-pixel error here, over a faint copy of the "
                          "first image, with a colour bar and its scale");
  compare_cmd
      ->add_option("--repeat", compare.options.repeat,
                   "Render N frames with each core; frame 1 is a warm-up and the median of frames "
                   "2…N is its time (default 1)")
      ->check(in_range(shadelab::app::kRepeatRange));
  compare_cmd
      ->add_option_function<std::string>(
          "--diff-scale",
          [&compare](const std::string& text) {
            shadelab::app::set_diff_scale(text, compare.options);
          },
          "The heat map's scale: E, the error it shows as white (default: the larger of the "
          "largest error and --fail); log, logarithmic over 3 decades up to the default; or "
          "log:E, up to E")
      ->check(CLI::Validator(
          [](std::string& text) { return shadelab::app::diff_scale_refusal(text); }, "E|log|log:E"));
  compare_cmd
      ->add_option("--fail", compare.options.fail,
                   "Per-pixel error (linear RGB) above which a pixel is off; default 1/255")
      ->check(number_rule(shadelab::app::fail_problem));
  compare_cmd
      ->add_option("--failpercent", compare.options.fail_percent,
                   "Percent of pixels that may be off (default 0.01)")
      ->check(number_rule(shadelab::app::fail_percent_problem));
  compare_cmd->add_flag("-q,--quiet", compare.quiet, "Print nothing but errors");
  compare_cmd->add_option("--frame", compare.frame,
                          "The frame of an animated scene to compare (default 0)");
  compare_cmd->add_option("--stats", compare.stats,
                          "Write the metrics and both cores' stats to this JSON file");

  return compare_cmd;
}

CLI::App* add_sweep(CLI::App& app, shadelab::cli::SweepArgs& sweep) {
  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep",
      "Speed against error: time every combination and measure it against the true surfaces");
  sweep_cmd->add_option("scene", sweep.scene, "Scene file (TOML) of analytic shapes")->required();
  add_list(sweep_cmd, "--tessellation", sweep.options.tessellations,
           "Tessellations t (sphere: stacks t, slices 2t; torus: sides t, segments 2t; "
           "teapot: t; plane: subdivisions t; default 4,8,16,32,64)",
           in_range(shadelab::app::kTessellationRange), "4,8,16");
  add_list(sweep_cmd, "--shading", sweep.options.shadings,
           "Shading modes: flat, gouraud, phong (default all three)",
           one_of(shadelab::names_of<shadelab::ShadingMode>()), "flat,phong");
  add_list(sweep_cmd, "--core", sweep.options.cores,
           "Cores: raycast, scanline (default both)", one_of(shadelab::triangle_core_names()),
           "raycast,scanline");
  add_list(sweep_cmd, "--spp", sweep.options.spps, "Samples per pixel, squares (default 1,4)",
           kSquareSpp, "1,4,16");
  add_list(sweep_cmd, "--interp", sweep.options.interps,
           "Scanline interpolation: perspective, screen (default perspective)",
           one_of(shadelab::names_of<shadelab::Interp>()), "perspective,screen");
  add_list(sweep_cmd, "--shadow-map", sweep.options.shadow_maps,
           "The scanline core's shadow-map sizes (a scene whose lights cast shadows; default: "
           "its own)",
           in_range(shadelab::app::kShadowMapRange), "256,1024,4096");
  sweep_cmd
      ->add_option("--reference-spp", sweep.options.reference_spp,
                   "Samples per pixel of the reference (default 64)")
      ->check(kSquareSpp);
  sweep_cmd
      ->add_option("--repeat", sweep.options.repeat,
                   "Frames timed per combination; the median is kept (default 5)")
      ->check(in_range(shadelab::app::kSweepRepeatRange));
  sweep_cmd->add_option("-o,--output", sweep.output,
                        "Directory for sweep.csv, sweep.json and the plots (default sweep/)");
  sweep_cmd->add_option("--width", sweep.options.width, "Image width")->check(image_side());
  sweep_cmd->add_option("--height", sweep.options.height, "Image height")->check(image_side());
  sweep_cmd->add_option("--threads", sweep.options.threads, "Threads (0: all cores)")
      ->check(in_range(shadelab::app::kThreadsRange));
  sweep_cmd->add_flag("-q,--quiet", sweep.quiet, "Print nothing but errors");
  sweep_cmd->add_option("--frame", sweep.options.frame,
                        "The frame of an animated scene (its camera path) to sweep (default 0)");

  return sweep_cmd;
}

CLI::App* add_info(CLI::App& app, shadelab::cli::InfoArgs& info) {
  CLI::App* info_cmd =
      app.add_subcommand("info", "Describe a scene: objects, triangles, lights, bounds, warnings");
  info_cmd->add_option("scene", info.scene, kSceneHelp);
  add_size_and_view_flags(info_cmd, info.overrides);
  add_shadow_flags(info_cmd, info.overrides);

  return info_cmd;
}

// "shadelab 0.1.0 (git 0123456789ab)": the version CMake gives and the revision it was built
// from; then what it runs on: the -march= it was built for, and Embree's kernels on this CPU.
std::string version() {
  const std::string revision = SHADELAB_REVISION, march = SHADELAB_MARCH_NAME;
  return fmt::format("shadelab {}{}\nbuilt for -march={}; {}", SHADELAB_VERSION,
                     revision.empty() ? "" : fmt::format(" (git {})", revision),
                     march.empty() ? "(the compiler's default)" : march,
                     shadelab::kernels_summary());
}

// A flag of one value given more than once, named as the user gave it ("" when none is): CLI11
// would say "At Most 1 required but received 2".
std::string given_twice(const CLI::App& sub, int argc, char** argv) {
  for (const CLI::Option* o : sub.get_options()) {
    if (o->get_expected_max() != 1 || o->get_type_size_max() < 1 || o->get_positional() ||
        o->get_multi_option_policy() != CLI::MultiOptionPolicy::Throw)
      continue;
    std::vector<std::string> names;
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
    for (const std::string& n : o->get_snames()) names.push_back("-" + n);
    std::vector<std::string> seen;
    for (int i = 2; i < argc; ++i) {
      const std::string arg = argv[i], flag = arg.substr(0, arg.find('='));
      if (std::find(names.begin(), names.end(), flag) != names.end()) seen.push_back(flag);
    }
    if (seen.size() > 1)
      return fmt::format("{}: {} is given {} times; give it once", sub.get_name(), seen[1],
                         seen.size());
  }
  return "";
}

// A subcommand or a long flag that is not one, with the nearest that is, a long flag given an
// empty value, or a flag of one value given twice ("" when every word is known, every --flag= has
// a value and none is repeated): CLI11's own messages name none of them.
std::string misspelt(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return "";
  const std::string command = argv[1];
  std::vector<std::string> commands;
  const CLI::App* sub = nullptr;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) {
    commands.push_back(s->get_name());
    if (s->get_name() == command) sub = s;
  }
  if (!sub)
    return fmt::format("unknown subcommand '{}'{}; the subcommands are {}", command,
                       shadelab::suggestion(command, commands), shadelab::join_quoted(commands));
  std::vector<std::string> flags = {"--help"};
  for (const CLI::Option* o : sub->get_options())
    for (const std::string& name : o->get_lnames()) flags.push_back("--" + name);
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) continue;
    const std::string flag = arg.substr(0, arg.find('='));
    if (std::find(flags.begin(), flags.end(), flag) == flags.end())
      return fmt::format("{}: unknown flag '{}'{}", command, flag,
                         shadelab::suggestion(flag, flags));
    // "--up=" is a flag given nothing, which CLI11 would answer with the next argument.
    if (arg.size() == flag.size() + 1) return fmt::format("{}: {}: an empty value", command, flag);
  }
  return given_twice(*sub, argc, argv);
}

// Parses the command line: -1 to go on, else the exit code (help or the version printed, or a
// usage error reported).
int parse(CLI::App& app, int argc, char** argv) {
  if (argc < 2) {  // bare `shadelab`: the usage, as a usage error
    std::fputs(app.help().c_str(), stderr);
    return shadelab::kExitBadInput;
  }
  if (const std::string problem = misspelt(app, argc, argv); !problem.empty())
    return report_failure(fmt::format("{} (see shadelab --help)", problem),
                          shadelab::kExitBadInput, false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion&) {
    std::puts(version().c_str());
    return shadelab::kExitOk;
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
    for (char& c : what)
      if (c == '\n') c = ' ';
    return report_failure(fmt::format("{} (see shadelab --help)", what), shadelab::kExitBadInput,
                          false);
  }

  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    shadelab::app::start_ranks(argc, argv);  // MPI under mpirun, before any thread (ranks.h)
  } catch (const shadelab::RunError& e) {
    // The MPI module cannot be loaded: MPI is not started, so each rank fails alone, alike, and
    // the first says it.
    const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
    if (!rank) rank = std::getenv("PMIX_RANK");
    if (!rank || std::string(rank) == "0")
      fmt::print(stderr, "shadelab: error: {}\n", shadelab::printable(e.what()));
    return shadelab::kExitRunFailure;
  }
  struct StopRanks {
    ~StopRanks() { shadelab::app::stop_ranks(); }
  } stop_ranks_on_return;
  shadelab::install_signal_cleanup();  // no temporary file outlives a signal
  shadelab::enable_flush_to_zero();    // docs/DESIGN.md: FTZ/DAZ in every thread, this one too
  CLI::App app{
      "shadelab: still images of triangle scenes on the CPU, by ray casting (Embree) and "
      "by scan conversion, shaded flat, Gouraud or Phong.\n"
      "Exit codes: 0 done, 1 compare: the images differ by more than it allows, 2 invalid input "
      "or usage, 3 failure while running, 128 + N signal N."};
  // The usage lines name the program as users call it, not the path it was started by.
  app.name("shadelab");
  app.set_version_flag("--version", version(), "Print the version and the git revision, and exit");
  app.require_subcommand(1);
  shadelab::cli::RenderArgs render;
  shadelab::cli::CompareArgs compare;
  shadelab::cli::SweepArgs sweep;
  shadelab::cli::InfoArgs info;
  const CLI::App* render_cmd = add_render(app, render);
  const CLI::App* compare_cmd = add_compare(app, compare);
  const CLI::App* sweep_cmd = add_sweep(app, sweep);
  const CLI::App* info_cmd = add_info(app, info);
  if (const int parsed = parse(app, argc, argv); parsed >= 0) return parsed;

  // One line for the first error (under mpirun, the first failing rank's, printed by rank 0).
  int code = shadelab::kExitBadInput;
  std::string error;
  bool agreed = false;
  try {
    if (*render_cmd) code = shadelab::cli::run_render(render);
    if (*compare_cmd) code = shadelab::cli::run_compare(compare);
    if (*sweep_cmd) code = shadelab::cli::run_sweep(sweep);
    if (*info_cmd) code = shadelab::cli::run_info(info);
  } catch (const shadelab::app::AgreedFailure& f) {
    error = shadelab::printable(f.message), code = f.code, agreed = true;
  } catch (const shadelab::InputError& e) {
    error = shadelab::printable(e.what()), code = shadelab::kExitBadInput;
  } catch (const shadelab::RunError& e) {
    error = shadelab::printable(e.what()), code = shadelab::kExitRunFailure;
  } catch (const std::bad_alloc&) {
    error = "out of memory", code = shadelab::kExitRunFailure;
  } catch (const std::exception& e) {
    error = shadelab::printable(e.what()), code = shadelab::kExitRunFailure;
  } catch (...) {
    error = "an unexpected failure", code = shadelab::kExitRunFailure;
  }
  if (!error.empty()) return report_failure(error, code, agreed);
  shadelab::app::stop_ranks();
  return code;
}
