#!/usr/bin/env python3
"""A model's default look, measured: the spread of its own pixels from dark to bright.

    bench/model_look.py [--build build] [--width 640] [--height 360] MODEL...

Each model file rendered as `shadelab render MODEL` renders it (the light rig, the ambient light
and the background model_scene gives it), by both triangle cores, through the Python module.
Prints, per model and core, the 5th, 50th and 95th percentiles of the sRGB code (0 to 255) of
the luminance of the pixels the model covers (every pixel not the background), and the spread
between the 5th and the 95th. docs/cli.md ("The look") quotes them; the goal is a 5th of at most
90 and a 95th of at least 200.
"""
import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def srgb_code(linear):
    linear = np.clip(linear, 0.0, 1.0)
    encoded = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)
    return 255.0 * encoded


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=360)
    parser.add_argument("models", nargs="+")
    args = parser.parse_args()
    sys.path.insert(0, os.path.join(args.build, "python"))
    import shadelab  # the module the build made

    print("| model | core | 5th | 50th | 95th | spread |")
    print("|---|---|---|---|---|---|")
    for path in args.models:
        scene = shadelab.load(path)
        for core in ("raycast", "scanline"):
            image = shadelab.render(scene, core=core, width=args.width, height=args.height)
            model = np.any(image != image[0, 0], axis=2)  # a corner is the background
            rgb = image[model]
            codes = srgb_code(0.2126 * rgb[:, 0] + 0.7152 * rgb[:, 1] + 0.0722 * rgb[:, 2])
            p5, p50, p95 = np.percentile(codes, [5, 50, 95])
            print(f"| {os.path.basename(path)} | {core} | {p5:.0f} | {p50:.0f} | {p95:.0f} "
                  f"| {p95 - p5:.0f} |")


if __name__ == "__main__":
    main()
