#!/usr/bin/env bash
# The whole test suite: style checks, C++ (ctest), Python (pytest), Blender headless (Debian's
# Blender and the bpy module of 4.2 LTS, 4.5 LTS and 5.0).
# then the sanitizer run (ASan + UBSan build, both suites again, a short fuzzing run:
# scripts/sanitize.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --all

echo "== style: clang-format, pyflakes"
git ls-files '*.cpp' '*.h' | xargs clang-format --dry-run --Werror
/usr/bin/python3 -m pyflakes addon tests bench

echo "== C++ tests"
(cd build && ctest --output-on-failure -j"$(nproc)")

echo "== Python tests"
PYTHONPATH=addon /usr/bin/python3 -m pytest -q -n "$(nproc)" tests/python

scripts/make_release.sh >/dev/null  # the suites install build/lanteri-<version>.zip
scripts/blender_suites.sh -q

echo "== Blender in a window (Xvfb, real mouse and keys with xdotool)"
/usr/bin/python3 -m pytest -q -p no:cacheprovider tests/gui

echo "== reliability: ASan + UBSan suites and short fuzzing"
scripts/sanitize.sh
