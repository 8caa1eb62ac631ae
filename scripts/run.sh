#!/usr/bin/env bash
# The main job on a built-in input: make a procedural bust, segment it into sculptor's planes,
# stylize it, and write out/ (segmented and stylized meshes, labels and the look used).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
input="${1:-builtin:head}"
build/cli/lanteri segment "$input" --regions 24 -o out/segmented.ply --labels-out out/labels.json
build/cli/lanteri stylize "$input" --labels out/labels.json --exaggeration 1.6 --planarize 0.2 \
  -o out/stylized.ply --save-params out/look.json
echo "== out/segmented.ply (per-face 'region'), out/stylized.ply, out/look.json"
