#!/usr/bin/env python3
"""Time to image by file format: one cold `shadelab render MODEL` a run, process start to PNG.

    bench/formats_to_image.py [--build build] [--runs 7] [--mesh scenes/models/bunny.off]

The mesh (default the bunny, 75,408 triangles) is written by this script as OBJ, binary PLY,
OFF, binary STL, glTF (.gltf + .bin) and GLB, each untextured; and as OBJ + MTL and as GLB with
a texture (scenes/models/globe.png, by spherical coordinates round the mesh's centre) — so
that every file holds the same triangles. Each is rendered at the default size (1280x720,
ray-cast Phong) RUNS times, the files taken in turns. Prints medians: the process's wall time
and peak memory, and each stage from --stats (load, prepare, build, render, write).
"""
import argparse
import json
import math
import os
import shutil
import statistics
import struct
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from time_to_image import run  # noqa: E402  (wall seconds, peak bytes, stdout of one process)
STAGES = ["load", "prepare", "build", "render", "write"]


def read_off(path):
    words = [w for line in open(path) for w in line.split("#")[0].split()]
    assert words[0] == "OFF"
    nv, nf = int(words[1]), int(words[2])
    at = 4
    verts = [tuple(map(float, words[at + 3 * i:at + 3 * i + 3])) for i in range(nv)]
    at += 3 * nv
    faces = []
    for _ in range(nf):
        k = int(words[at])
        faces.append(tuple(int(w) for w in words[at + 1:at + 1 + k]))
        at += 1 + k
    tris = [(f[0], f[j], f[j + 1]) for f in faces for j in range(1, len(f) - 1)]
    return verts, tris


def uv_of(verts):
    """Spherical coordinates of each vertex round the bounds' centre, as texture coordinates."""
    lo = [min(v[i] for v in verts) for i in range(3)]
    hi = [max(v[i] for v in verts) for i in range(3)]
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    uvs = []
    for v in verts:
        x, y, z = (v[i] - c[i] for i in range(3))
        r = math.sqrt(x * x + y * y + z * z) or 1.0
        uvs.append((0.5 + math.atan2(x, z) / (2 * math.pi), 0.5 + math.asin(max(-1, min(1, y / r))) / math.pi))
    return uvs


def write_obj(path, verts, tris, uvs=None, mtl=None):
    with open(path, "w") as f:
        if mtl:
            f.write(f"mtllib {os.path.basename(mtl)}\nusemtl textured\n")
        f.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in verts)
        if uvs:
            f.writelines(f"vt {u:.6f} {v:.6f}\n" for u, v in uvs)
            f.writelines(f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}\n" for a, b, c in tris)
        else:
            f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in tris)
    if mtl:
        with open(mtl, "w") as f:
            f.write("newmtl textured\nKa 1 1 1\nKd 1 1 1\nKs 0.3 0.3 0.3\nNs 40\nmap_Kd globe.png\n")


def write_ply(path, verts, tris):
    with open(path, "wb") as f:
        f.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\n"
                "property float x\nproperty float y\nproperty float z\n"
                f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n".encode())
        f.write(b"".join(struct.pack("<3f", *v) for v in verts))
        f.write(b"".join(struct.pack("<B3i", 3, *t) for t in tris))


def write_off(path, verts, tris):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(verts)} {len(tris)} 0\n")
        f.writelines(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in verts)
        f.writelines(f"3 {a} {b} {c}\n" for a, b, c in tris)


def write_stl(path, verts, tris):
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *verts[i]) for i in t) + b"\0\0")


def gltf_parts(verts, tris, uvs=None, image=None):
    """The glTF JSON and its one binary buffer: positions, (texture coordinates,) indices, (the
    PNG)."""
    pos = b"".join(struct.pack("<3f", *v) for v in verts)
    idx = b"".join(struct.pack("<3I", *t) for t in tris)
    tex = b"".join(struct.pack("<2f", u, 1 - v) for u, v in uvs) if uvs else b""  # glTF: v down
    png = image or b""
    buf = pos + tex + idx + png
    pad = (4 - len(buf) % 4) % 4
    buf += b"\0" * pad
    lo = [min(v[i] for v in verts) for i in range(3)]
    hi = [max(v[i] for v in verts) for i in range(3)]
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(verts), "type": "VEC3",
                  "min": lo, "max": hi}]
    attributes = {"POSITION": 0}
    if uvs:
        views.append({"buffer": 0, "byteOffset": len(pos), "byteLength": len(tex), "target": 34962})
        accessors.append({"bufferView": 1, "componentType": 5126, "count": len(uvs), "type": "VEC2"})
        attributes["TEXCOORD_0"] = 1
    views.append({"buffer": 0, "byteOffset": len(pos) + len(tex), "byteLength": len(idx), "target": 34963})
    accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": 3 * len(tris),
                      "type": "SCALAR"})
    prim = {"attributes": attributes, "indices": len(accessors) - 1}
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0,
           "nodes": [{"mesh": 0}], "meshes": [{"primitives": [prim]}], "bufferViews": views,
           "accessors": accessors, "buffers": [{"byteLength": len(buf)}]}
    if image:
        views.append({"buffer": 0, "byteOffset": len(pos) + len(tex) + len(idx), "byteLength": len(png)})
        doc["images"] = [{"bufferView": len(views) - 1, "mimeType": "image/png"}]
        doc["textures"] = [{"source": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                      "metallicFactor": 0.0, "roughnessFactor": 0.5}}]
        prim["material"] = 0
    return doc, buf


def write_gltf(path, verts, tris):
    doc, buf = gltf_parts(verts, tris)
    bin_path = os.path.splitext(path)[0] + ".bin"
    doc["buffers"][0]["uri"] = os.path.basename(bin_path)
    open(bin_path, "wb").write(buf)
    open(path, "w").write(json.dumps(doc))


def write_glb(path, verts, tris, uvs=None, image=None):
    doc, buf = gltf_parts(verts, tris, uvs, image)
    text = json.dumps(doc).encode()
    text += b" " * ((4 - len(text) % 4) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(buf), 0x004E4942) + buf
    open(path, "wb").write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--mesh", default=os.path.join(ROOT, "scenes", "models", "bunny.off"))
    args = ap.parse_args()
    exe = os.path.join(args.build, "shadelab")
    verts, tris = read_off(args.mesh)
    uvs = uv_of(verts)
    png = open(os.path.join(ROOT, "scenes", "models", "globe.png"), "rb").read()
    with tempfile.TemporaryDirectory() as d:
        shutil.copy(os.path.join(ROOT, "scenes", "models", "globe.png"), d)
        files = {
            "OBJ": os.path.join(d, "m.obj"), "PLY (binary)": os.path.join(d, "m.ply"),
            "OFF": os.path.join(d, "m.off"), "STL (binary)": os.path.join(d, "m.stl"),
            "glTF (+ .bin)": os.path.join(d, "m.gltf"), "GLB": os.path.join(d, "m.glb"),
            "OBJ + MTL, PNG texture": os.path.join(d, "t.obj"),
            "GLB, embedded PNG texture": os.path.join(d, "t.glb"),
        }
        write_obj(files["OBJ"], verts, tris)
        write_ply(files["PLY (binary)"], verts, tris)
        write_off(files["OFF"], verts, tris)
        write_stl(files["STL (binary)"], verts, tris)
        write_gltf(files["glTF (+ .bin)"], verts, tris)
        write_glb(files["GLB"], verts, tris)
        write_obj(files["OBJ + MTL, PNG texture"], verts, tris, uvs, os.path.join(d, "t.mtl"))
        write_glb(files["GLB, embedded PNG texture"], verts, tris, uvs, png)
        stats = os.path.join(d, "s.json")
        rows = {k: [] for k in files}
        for _ in range(args.runs):
            for label, path in files.items():
                wall, peak, _ = run([exe, "render", path, "-q", "--stats", stats, "-o", os.path.join(d, "x.png")])
                rows[label].append((wall, peak, json.load(open(stats))["seconds"]))
        print(f"{len(tris):,} triangles, {args.runs} runs each, medians "
              f"(`bench/formats_to_image.py --runs {args.runs}`)\n")
        print("| file | bytes | wall | peak | " + " | ".join(STAGES) + " |")
        print("|---" * (4 + len(STAGES)) + "|")
        for label, path in files.items():
            r = rows[label]
            med = lambda f: statistics.median(f(x) for x in r)
            size = os.path.getsize(path) + (os.path.getsize(os.path.splitext(path)[0] + ".bin")
                                            if path.endswith(".gltf") else 0)
            print(f"| {label} | {size / 1e6:.1f} MB | {med(lambda x: x[0]) * 1e3:.0f} ms | "
                  f"{med(lambda x: x[1]) / 2**20:.0f} MiB | " +
                  " | ".join(f"{med(lambda x, s=s: x[2].get(s, 0)) * 1e3:.1f}" for s in STAGES) + " |")


if __name__ == "__main__":
    main()
