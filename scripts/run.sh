#!/usr/bin/env bash
# The main job on a built-in input: make the procedural bust, segment it into the planes of the
# head (the face template), stylize it with the `sculpted` look, and write out/: the segmented
# and stylized meshes, the look, and a before/after report (out/report/report.html and the
# side-by-side picture, rendered by Blender).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --render
mkdir -p out
input="${1:-builtin:head}"
build/cli/lanteri segment "$input" --method template -o out/segmented.ply \
  --labels-out out/labels.json --landmarks-out out/landmarks.json
build/cli/lanteri stylize "$input" --labels out/labels.json --landmarks out/landmarks.json \
  --preset sculpted -o out/stylized.ply --save-params out/look.json --report out/report
echo "== out/report/report.html (open it in a browser), out/report/side_by_side.png,"
echo "   out/segmented.ply (per-face 'region'), out/stylized.ply, out/look.json"
