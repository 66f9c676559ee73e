#!/usr/bin/env python3
"""A still too large for one process's share: `mpirun -n R shadelab render --distribute objects`
against one process, and the pixels where the two disagree (exact depth ties).

    bench/distribute_objects.py [--build build] [--runs 3]

1. Time and memory. Four spheres of 1.96M triangles each (stacks 700, slices 1400; 7.8M in all)
   at 1920x1080, 1 spp, the ray-cast and the scanline core, Phong, interleaved RUNS times:
   one process with 2 threads (no mpirun), then 2 ranks x 1 thread sharing the tiles (every
   rank loads the whole scene) and sharing the objects. Prints medians of the wall clock of the
   whole run and each rank's peak memory (--stats, getrusage).
2. Ties. For scenes in which objects meet or coincide, the number of pixels of the 2-rank
   --distribute objects image (8-bit) that differ from the single process's, each core.
Sets OpenMPI's run-as-root variables for its own mpirun only.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MPI_ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
LIGHT = "[[lights]]\nposition = [-3, 4, 6]\n"

FOUR_SPHERES = (
    "[camera]\neye = [0, 0.5, 7]\nfov_y = 45\n[image]\nwidth = 1920\nheight = 1080\n" + LIGHT +
    "".join(f"[[objects]]\nshape = \"sphere\"\nstacks = 700\nslices = 1400\nscale = 0.9\n"
            f"translate = [{x}, 0, 0]\n" for x in (-3, -1, 1, 3)))

TIE_SCENES = {
    # The bunny and the teapot side by side (the test suite's scene).
    "bunny and teapot": (
        "[camera]\neye = [0.5, 1.2, 4]\n[image]\nwidth = 640\nheight = 360\n[render]\nspp = 4\n"
        + LIGHT + f"[[objects]]\nmesh = \"{ROOT}/scenes/models/bunny.off\"\nscale = 6\n"
        "translate = [-0.8, -0.4, 0]\n[[objects]]\nshape = \"teapot\"\nscale = 0.4\n"
        "translate = [0.8, -0.3, 0]\n"),
    # Two spheres through each other, in front of a plane: curves of intersection.
    "crossing spheres": (
        "[camera]\neye = [0.3, 0.8, 5]\n[image]\nwidth = 640\nheight = 360\n[render]\nspp = 4\n"
        + LIGHT + "[[objects]]\nshape = \"sphere\"\ntranslate = [-0.4, 0, 0]\n"
        "[[objects]]\nshape = \"sphere\"\nradius = 0.8\ntranslate = [0.5, 0.1, 0.3]\n"
        "[[objects]]\nshape = \"plane\"\nsize = 8\nrotate = [90, 0, 0]\n"
        "translate = [0, 0, -2]\n"),
    # Two planes in one plane, half overlapping, of two colours: every overlapping sample a tie.
    "coplanar planes": (
        "[camera]\neye = [0, 2, 4]\n[image]\nwidth = 640\nheight = 360\n" + LIGHT +
        "[materials.red]\nkd = [0.8, 0.1, 0.1]\n[materials.blue]\nkd = [0.1, 0.1, 0.8]\n"
        "[[objects]]\nshape = \"plane\"\nsize = 2\nmaterial = \"red\"\ntranslate = [-0.5, 0, 0]\n"
        "[[objects]]\nshape = \"plane\"\nsize = 2\nmaterial = \"blue\"\ntranslate = [0.5, 0, 0]\n"),
}


def run(cmd, env=None):
    """Wall seconds and peak memory (bytes) of one command, which must succeed. The peak is the
    process's own: under mpirun, mpirun's, not its ranks' (those are in --stats)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    _, err = proc.communicate()
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {proc.returncode}: {err.decode().strip()}")
    return wall


def run_alone(cmd):
    """Wall seconds and peak RSS (bytes) of a command run without mpirun."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"{' '.join(cmd)}: {proc.stderr.read().decode().strip()}")
    return wall, usage.ru_maxrss * 1024


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    magic, size, _maxval, pixels = data.split(b"\n", 3)
    assert magic == b"P6", path
    return pixels


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    exe = os.path.join(args.build, "shadelab")
    mpirun = ["mpirun", "--oversubscribe", "-n", "2"]
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, "four_spheres.toml")
        with open(scene, "w") as f:
            f.write(FOUR_SPHERES)
        stats = os.path.join(tmp, "s.json")
        png = os.path.join(tmp, "x.png")
        print("Four spheres, 7.8M triangles, 1920x1080, Phong; medians of", args.runs, "runs")
        print("| core | run | wall (s) | peak memory a rank |")
        print("|---|---|---|---|")
        for core in ("raycast", "scanline"):
            base = [exe, "render", scene, "-q", "--core", core, "-o", png, "--stats", stats]
            ways = {
                "1 process x 2 threads": (base + ["--threads", "2"], None),
                "2 ranks x 1 thread, tiles": (mpirun + base + ["--threads", "1"], MPI_ENV),
                "2 ranks x 1 thread, objects": (
                    mpirun + base + ["--threads", "1", "--distribute", "objects"], MPI_ENV),
            }
            walls = {k: [] for k in ways}
            peaks = {k: [] for k in ways}
            for _ in range(args.runs):
                for name, (cmd, env) in ways.items():
                    if env is None:
                        wall, peak = run_alone(cmd)
                    else:
                        wall = run(cmd, env)
                        with open(stats) as f:
                            peak = max(r["peak_bytes"] for r in json.load(f)["ranks"])
                    walls[name].append(wall)
                    peaks[name].append(peak)
            for name in ways:
                print(f"| {core} | {name} | {statistics.median(walls[name]):.2f} | "
                      f"{statistics.median(peaks[name]) / 2**20:.0f} MiB |")

        print()
        print("Pixels (8-bit) of the 2-rank --distribute objects image unlike the single process's")
        print("| scene | raycast | scanline |")
        print("|---|---|---|")
        for name, text in TIE_SCENES.items():
            path = os.path.join(tmp, "ties.toml")
            with open(path, "w") as f:
                f.write(text)
            counts = []
            for core in ("raycast", "scanline"):
                one, two = os.path.join(tmp, "one.ppm"), os.path.join(tmp, "two.ppm")
                run([exe, "render", path, "-q", "--core", core, "-o", one])
                run(mpirun + [exe, "render", path, "-q", "--core", core, "--distribute", "objects",
                              "-o", two], MPI_ENV)
                a, b = read_ppm(one), read_ppm(two)
                differ = sum(1 for i in range(0, len(a), 3) if a[i:i + 3] != b[i:i + 3])
                counts.append(f"{differ} of {len(a) // 3}")
            print(f"| {name} | {counts[0]} | {counts[1]} |")


if __name__ == "__main__":
    main()
