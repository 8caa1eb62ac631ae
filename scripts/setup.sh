#!/usr/bin/env bash
# Installs what Lanteri needs from Debian 12 and builds it (Release) into build/.
#   scripts/setup.sh          core: the library, the `lanteri` CLI, the Python extension
#   scripts/setup.sh --render also Blender, which renders the main job's report
#   scripts/setup.sh --all    also what the test suite needs (GoogleTest, pytest, Blender, Xvfb,
#                             xdotool, and the bpy module of Blender 4.2+ in build/venv-bpy-*)
set -euo pipefail
cd "$(dirname "$0")/.."

core=(build-essential cmake pkg-config libeigen3-dev libceres-dev libopenmesh-dev libcgal-dev libnanoflann-dev
      pybind11-dev nlohmann-json3-dev python3-dev python3-numpy libgtest-dev libbenchmark-dev)
# clang, its OpenMP and its sanitizer/libFuzzer runtime for scripts/sanitize.sh (the runtime
# package is named after clang's version: libclang-rt-14-dev on Debian 12, -19- on Debian 13).
extra=(python3-pytest python3-pytest-xdist python3-pyflakes clang-format blender xvfb xdotool python3-venv clang libomp-dev)
wanted=("${core[@]}")
[[ "${1:-}" == "--all" ]] && wanted+=("${extra[@]}")
[[ "${1:-}" == "--render" ]] && wanted+=(blender)  # the main job's report renders with Blender

missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
sudo=""
[[ $(id -u) -ne 0 ]] && sudo="sudo"
if ((${#missing[@]})); then
  echo "== installing: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [[ "${1:-}" == "--all" ]]; then
  clang_major=$(clang -dumpversion | cut -d. -f1)
  runtime=libclang-rt-${clang_major}-dev
  if ! dpkg-query -W -f='${Status}' "$runtime" 2>/dev/null | grep -q "install ok installed"; then
    if apt-cache show "$runtime" >/dev/null 2>&1; then
      echo "== installing: $runtime"
      DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$runtime"
    fi  # older Debian ships the runtime inside the clang package itself
  fi
fi

# Blender loads Debian's /usr/bin/python3: build the extension for that one, whatever python3
# comes first on PATH.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
cmake --build build -j"$(nproc)"
if [[ "${1:-}" == "--all" ]]; then scripts/bpy_venvs.sh; fi
