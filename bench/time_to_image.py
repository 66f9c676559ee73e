#!/usr/bin/env python3
"""Time to image: what a user waits for one still, process start to file, against the minimal
Embree program (bench/embree_still.cpp) building and tracing the same mesh.

    bench/time_to_image.py [--build build] [--runs 5]

Runs, interleaved, RUNS times each:
  * shadelab render of a 4M-triangle sphere (shape = "sphere", stacks 1000, slices 2000) at
    1920x1080 to PNG: ray-cast Phong from the shape, from a binary PLY and from an OFF file of the
    same mesh, and scanline Phong and Gouraud from the shape;
  * embree_still 1000 2000 1920 1080 (its build + trace is the baseline);
  * the bunny (scenes/bunny.toml, 1280x720) to PNG, and `shadelab --help`.
Prints medians: wall time, peak memory (bytes a triangle for the sphere), each stage from
--stats, and each sphere still's wall divided by the baseline median.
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
STACKS, SLICES = 1000, 2000
TRIANGLES = 2 * (STACKS - 1) * SLICES
STAGES = ["load", "prepare", "build", "render", "write"]


def run(cmd):
    """Wall seconds and peak RSS (bytes) of one child process."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    out = proc.stdout.read().decode()
    err = proc.stderr.read().decode()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {proc.returncode}: {err.strip()}")
    return wall, usage.ru_maxrss * 1024, out


def write_sphere_files(directory):
    """The shape's mesh as a binary PLY and an OFF file (vertices and faces as shadelab makes
    them: poles, rings, a fan at each pole, two triangles a quad)."""
    import math
    import struct
    verts = [(0.0, 1.0, 0.0)]
    for i in range(1, STACKS):
        th = math.pi * i / STACKS
        for j in range(SLICES):
            ph = 2 * math.pi * j / SLICES
            verts.append((math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph)))
    verts.append((0.0, -1.0, 0.0))
    south = len(verts) - 1

    def ring(i, j):
        return 1 + (i - 1) * SLICES + j % SLICES

    faces = [(0, ring(1, j), ring(1, j + 1)) for j in range(SLICES)]
    for i in range(1, STACKS - 1):
        for j in range(SLICES):
            a, b, c, d = ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)
            faces.append((a, b, c))
            faces.append((a, c, d))
    faces += [(south, ring(STACKS - 1, j + 1), ring(STACKS - 1, j)) for j in range(SLICES)]
    ply = os.path.join(directory, "sphere4m.ply")
    with open(ply, "wb") as f:
        f.write((f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\n"
                 "property float x\nproperty float y\nproperty float z\n"
                 f"element face {len(faces)}\nproperty list uchar uint vertex_indices\n"
                 "end_header\n").encode())
        f.write(b"".join(struct.pack("<3f", *v) for v in verts))
        f.write(b"".join(struct.pack("<B3I", 3, *t) for t in faces))
    off = os.path.join(directory, "sphere4m.off")
    with open(off, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(faces)} 0\n")
        f.writelines("%.9g %.9g %.9g\n" % v for v in verts)
        f.writelines("3 %d %d %d\n" % t for t in faces)
    return ply, off


def scene(directory, name, obj, core):
    path = os.path.join(directory, name + ".toml")
    with open(path, "w") as f:
        f.write('[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\n'
                '[image]\nwidth = 1920\nheight = 1080\n'
                f'[render]\ncore = "{core}"\n[[objects]]\n{obj}\n')
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--write-files", metavar="DIR", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.write_files:
        write_sphere_files(args.write_files)
        return
    exe = os.path.join(args.build, "shadelab")
    floor = os.path.join(args.build, "bench", "embree_still")
    with tempfile.TemporaryDirectory() as tmp:
        print("writing the 4M-triangle PLY and OFF files ...", file=sys.stderr)
        # In a process of its own: a child's peak memory counts what its parent held at fork,
        # and this one holds the 4M faces.
        subprocess.run([sys.executable, os.path.abspath(__file__), "--write-files", tmp],
                       check=True)
        ply, off = os.path.join(tmp, "sphere4m.ply"), os.path.join(tmp, "sphere4m.off")
        shape = f'shape = "sphere"\nstacks = {STACKS}\nslices = {SLICES}'
        stills = {
            "ray-cast Phong, shape": (scene(tmp, "shape-rc", shape, "raycast"), "phong"),
            "ray-cast Phong, binary PLY": (scene(tmp, "ply-rc", f'mesh = "{ply}"', "raycast"),
                                          "phong"),
            "ray-cast Phong, OFF": (scene(tmp, "off-rc", f'mesh = "{off}"', "raycast"), "phong"),
            "scanline Phong, shape": (scene(tmp, "shape-sl", shape, "scanline"), "phong"),
            "scanline Gouraud, shape": (scene(tmp, "shape-sl", shape, "scanline"), "gouraud"),
        }
        png, stats = os.path.join(tmp, "out.png"), os.path.join(tmp, "stats.json")
        results = {k: [] for k in stills}
        baseline, bunny, helps = [], [], []
        for r in range(args.runs):
            print(f"run {r + 1} of {args.runs} ...", file=sys.stderr)
            _, _, out = run([floor, str(STACKS), str(SLICES), "1920", "1080"])
            b = json.loads(out)
            baseline.append((b["build_s"], b["trace_s"]))
            for name, (path, mode) in stills.items():
                wall, rss, _ = run([exe, "render", path, "--shading", mode, "-q", "-o", png,
                                    "--stats", stats])
                with open(stats) as f:
                    sec = json.load(f)["seconds"]
                results[name].append((wall, rss, [sec[s] for s in STAGES]))
            wall, rss, _ = run([exe, "render", os.path.join(ROOT, "scenes", "bunny.toml"), "-q",
                                "-o", png, "--stats", stats])
            with open(stats) as f:
                sec = json.load(f)["seconds"]
            bunny.append((wall, rss, [sec[s] for s in STAGES]))
            helps.append(run([exe, "--help"])[0])

    med = statistics.median
    base = med(b + t for b, t in baseline)
    print(f"Medians of {args.runs} runs, interleaved (bench/time_to_image.py).\n")
    print(f"Baseline (embree_still {STACKS} {SLICES} 1920 1080): build "
          f"{med(b for b, _ in baseline):.2f} s + trace {med(t for _, t in baseline):.3f} s "
          f"= {base:.2f} s\n")
    print("| still | wall | ÷ baseline | peak memory | " + " | ".join(STAGES) + " |")
    print("|---|---|---|---|" + "---|" * len(STAGES))
    for name, rows in results.items():
        wall = med(w for w, _, _ in rows)
        rss = med(m for _, m, _ in rows)
        stages = [med(s[i] for _, _, s in rows) for i in range(len(STAGES))]
        print(f"| 4M sphere, {name} | {wall:.2f} s | {wall / base:.2f} | "
              f"{rss / 2**20:.0f} MiB ({rss / TRIANGLES:.0f} B/triangle) | " +
              " | ".join(f"{s:.3f}" for s in stages) + " |")
    wall, rss = med(w for w, _, _ in bunny), med(m for _, m, _ in bunny)
    stages = [med(s[i] for _, _, s in bunny) for i in range(len(STAGES))]
    print(f"| bunny 1280×720 | {1e3 * wall:.0f} ms | | {rss / 2**20:.0f} MiB | " +
          " | ".join(f"{s:.3f}" for s in stages) + " |")
    print(f"\n`shadelab --help`: {1e3 * med(helps):.0f} ms")


if __name__ == "__main__":
    main()
