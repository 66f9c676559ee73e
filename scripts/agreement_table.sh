#!/usr/bin/env bash
# Prints docs/performance.md's agreement table: `shadelab compare` on every example scene and mode.
# Usage: scripts/agreement_table.sh [SPP]
set -euo pipefail
cd "$(dirname "$0")/.."
spp=${1:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| scene | mode | pixels > 1/255 | max error | visibility agreement | raycast s | scanline s |"
echo "|---|---|---|---|---|---|---|"
for scene in scenes/*.toml; do
  for mode in flat gouraud phong; do
    build/shadelab compare "$scene" --shading "$mode" --spp "$spp" -q --stats "$tmp/c.json" || true
    python3 - "$tmp/c.json" "$(basename "$scene" .toml)" "$mode" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {sys.argv[3]} | {d['over_threshold']} ({100*d['over_fraction']:.4f} %) | "
      f"{d['max_error']:.2g} | {100*d['visibility_agreement']:.4f} % | "
      f"{d['a']['seconds']['render']:.3f} | {d['b']['seconds']['render']:.3f} |")
PY
  done
done
