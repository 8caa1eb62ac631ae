#!/usr/bin/env bash
# The whole test suite: style checks, C++ (ctest), Python (pytest), Blender headless, then the
# sanitizer run (ASan + UBSan build, both suites again, a short fuzzing run: scripts/sanitize.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --all

echo "== style: clang-format, pyflakes"
git ls-files '*.cpp' '*.h' | xargs clang-format --dry-run --Werror
/usr/bin/python3 -m pyflakes addon tests bench

echo "== C++ tests"
(cd build && ctest --output-on-failure -j"$(nproc)")

echo "== Python tests"
PYTHONPATH=addon /usr/bin/python3 -m pytest -q tests/python

echo "== Blender tests (headless)"
blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- -q

echo "== reliability: ASan + UBSan suites and short fuzzing"
scripts/sanitize.sh
