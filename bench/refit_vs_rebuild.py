#!/usr/bin/env python3
"""A sequence's BVH: refit against rebuild, as `shadelab render` meets them.

    bench/refit_vs_rebuild.py [--build build] [--runs 3] [--levels 9] [--frames 24]

A plane of 2^L subdivisions rising into a terrain of L levels (2·4^L triangles; L = 9: 524,288)
over FRAMES frames at 1920×1080, ray-cast Phong, rendered RUNS times with --bvh-update refit
and with rebuild, interleaved. From each run's --stats: the BVH's seconds a frame (the build of
frame 0 apart) and the frame's render seconds early (frames 1–3) and late (the last three), so
that what refitting costs the BVH's quality shows. Prints medians over the runs.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--levels", type=int, default=9)
    ap.add_argument("--frames", type=int, default=24)
    args = ap.parse_args()
    exe = os.path.join(args.build, "shadelab")
    n = 2 ** args.levels
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, "morph.toml")
        with open(scene, "w") as f:
            f.write(f"[animation]\nframes = {args.frames}\n[camera]\neye = [0, 6.5, 12]\n"
                    "look_at = [0, 0.3, 0]\n[[camera.keys]]\nframe = 0\neye = [0, 6.5, 12]\n"
                    f"[[camera.keys]]\nframe = {args.frames - 1}\neye = [9.5, 4.5, 8]\n"
                    "[image]\nwidth = 1920\nheight = 1080\n[[lights]]\ntype = \"directional\"\n"
                    "direction = [-1, -1.2, -0.6]\n[[objects]]\nshape = \"plane\"\nsize = 10\n"
                    f"subdivisions = {n}\nmorph_to = {{ shape = \"terrain\", size = 10, "
                    f"levels = {args.levels}, roughness = 0.55, seed = 7 }}\n"
                    "ease = \"smoothstep\"\n")
        rows = {"refit": [], "rebuild": []}
        for r in range(args.runs):
            for mode in rows:
                print(f"run {r + 1}/{args.runs}: {mode}", file=sys.stderr)
                stats = os.path.join(tmp, "s.json")
                subprocess.run([exe, "render", scene, "-q", "--bvh-update", mode, "-o",
                                os.path.join(tmp, "f_%04d.png"), "--stats", stats], check=True)
                with open(stats) as f:
                    per = json.load(f)["per_frame"]
                rows[mode].append((per[0]["build"],
                                   statistics.median(p["build"] for p in per[1:]),
                                   statistics.median(p["render"] for p in per[1:4]),
                                   statistics.median(p["render"] for p in per[-3:]),
                                   statistics.median(p["prepare"] for p in per[1:])))
    med = statistics.median
    print(f"{2 * n * n} triangles, {args.frames} frames at 1920×1080, medians of {args.runs} runs "
          "(bench/refit_vs_rebuild.py)\n")
    print("| BVH | frame 0 build | BVH a frame after | frame, frames 1–3 | frame, last 3 | "
          "prepare a frame |")
    print("|---|---|---|---|---|---|")
    for mode, rs in rows.items():
        cols = [med(x[i] for x in rs) for i in range(5)]
        print(f"| {mode} | {1e3 * cols[0]:.0f} ms | {1e3 * cols[1]:.1f} ms | "
              f"{1e3 * cols[2]:.1f} ms | {1e3 * cols[3]:.1f} ms | {1e3 * cols[4]:.0f} ms |")


if __name__ == "__main__":
    main()
