#!/usr/bin/env python3
"""Writes scenes/models/globe.{obj,mtl,png}: a UV sphere (48 × 24 quads, texture coordinates
u = longitude, v = latitude, the seam and the poles split as an artist would) and a 256 × 128
texture of bands and a checker, for the textured example scene (scenes/textured.toml).

    scripts/make_globe.py [DIR]
"""
import math
import os
import struct
import sys
import zlib

SLICES, STACKS = 48, 24
W, H = 256, 128


def png(path, width, height, rgb_rows):
    raw = b"".join(b"\x00" + bytes(row) for row in rgb_rows)

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" +
                chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def texel(x, y):
    """Latitude bands (sea blue, sand, green, ice) with an 8 x 4 checker of shading on top."""
    lat = (y + 0.5) / H  # 0 at the top (north)
    if lat < 0.1 or lat > 0.9:
        base = (235, 240, 245)
    elif abs(lat - 0.5) < 0.12:
        base = (40, 90, 200)
    elif abs(lat - 0.5) < 0.25:
        base = (210, 180, 110)
    else:
        base = (60, 150, 70)
    light = ((x * 8 // W) + (y * 4 // H)) % 2
    return tuple(int(c * (0.75 if light else 1.0)) for c in base)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes", "models")
    png(os.path.join(out, "globe.png"), W, H,
        [[c for x in range(W) for c in texel(x, y)] for y in range(H)])
    with open(os.path.join(out, "globe.mtl"), "w") as f:
        f.write("# written by scripts/make_globe.py\nnewmtl globe\nKa 1 1 1\nKd 1 1 1\n"
                "Ks 0.3 0.3 0.3\nNs 40\nmap_Kd globe.png\n")
    lines = ["# written by scripts/make_globe.py: a unit UV sphere, textured", "mtllib globe.mtl"]
    for i in range(STACKS + 1):
        theta = math.pi * i / STACKS
        for j in range(SLICES + 1):
            phi = 2 * math.pi * j / SLICES
            lines.append(f"v {math.sin(theta) * math.cos(phi):.6f} {math.cos(theta):.6f} "
                         f"{-math.sin(theta) * math.sin(phi):.6f}")
            lines.append(f"vt {j / SLICES:.6f} {1 - i / STACKS:.6f}")
    lines.append("usemtl globe")

    def index(i, j):
        return i * (SLICES + 1) + j + 1

    for i in range(STACKS):
        for j in range(SLICES):
            a, b, c, d = index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)
            if i == 0:
                lines.append(f"f {a}/{a} {b}/{b} {c}/{c}")
            elif i == STACKS - 1:
                lines.append(f"f {a}/{a} {b}/{b} {d}/{d}")
            else:
                lines.append(f"f {a}/{a} {b}/{b} {c}/{c} {d}/{d}")
    with open(os.path.join(out, "globe.obj"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
