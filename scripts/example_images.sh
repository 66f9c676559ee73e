#!/bin/sh
# Renders every scene of scenes/ with both triangle cores in the three shading modes, as EXR,
# into OUTDIR, and prints the images' SHA-256 sums: run it before and after a change that must
# leave every image byte-identical, and diff the two lists.
#   scripts/example_images.sh OUTDIR [SHADELAB]     (SHADELAB: default build/shadelab)
set -eu
out=${1:?usage: scripts/example_images.sh OUTDIR [SHADELAB]}
bin=${2:-build/shadelab}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
for scene in "$here"/scenes/*.toml; do
  name=$(basename "$scene" .toml)
  for core in raycast scanline; do
    for shading in flat gouraud phong; do
      if grep -q '^\[animation\]' "$scene"; then   # an animation: two frames of its middle
        "$bin" render -q "$scene" --core "$core" --shading "$shading" --frames 23:24 \
          -o "$out/$name.$core.$shading.%02d.exr"
      else
        "$bin" render -q "$scene" --core "$core" --shading "$shading" -o "$out/$name.$core.$shading.exr"
      fi
    done
  done
done
cd "$out" && sha256sum -- *.exr
