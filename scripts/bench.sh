#!/usr/bin/env bash
# Speed figures (medians, this machine): segmentation, abstraction, set-up and interactive
# updates on 30k and 375k-vertex heads and the bunny. Heads come from ../shared when present,
# else from the built-in bust.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
PYTHONPATH=addon /usr/bin/python3 bench/bench_pipeline.py "$@"
