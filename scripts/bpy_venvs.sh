#!/usr/bin/env bash
# Blender's `bpy` module from the Python package index: one virtual environment per tested
# version (build/venv-bpy-<version>) for the headless add-on suite, beside Debian's Blender.
#   scripts/bpy_venvs.sh          create the missing ones (and the core for Python 3.11)
#   scripts/bpy_venvs.sh --list   print their Pythons, one a line (what scripts/test.sh runs)
# bpy wheels exist for CPython 3.11 only: the venvs are made from a Python 3.11 (Debian 12's
# /usr/bin/python3, or a python3.11 on PATH), and the core is built for it too when the system
# Python is another one (Debian 13). numpy stays below 2: the core's bindings (pybind11 2.10 of
# Debian 12) misread numpy 2 arrays.
set -euo pipefail
cd "$(dirname "$0")/.."
VERSIONS=(4.2.23 4.5.15 5.0.1)  # 4.2 LTS, 4.5 LTS, the newest for Python 3.11

if [[ "${1:-}" == "--list" ]]; then
  for v in "${VERSIONS[@]}"; do
    [[ -x build/venv-bpy-$v/bin/python ]] && echo "build/venv-bpy-$v/bin/python"
  done
  exit 0
fi

python311=""
for p in /usr/bin/python3 /usr/bin/python3.11 "$(command -v python3.11 || true)"; do
  if [[ -n "$p" && -x "$p" ]] && "$p" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    python311=$p
    break
  fi
done
if [[ -z "$python311" ]]; then
  echo "== no Python 3.11 here: the bpy-module suites (Blender 4.2+) are skipped"
  exit 0
fi
if [[ "$python311" != /usr/bin/python3 ]] && ! ls addon/lanteri/_core.cpython-311-*.so >/dev/null 2>&1; then
  echo "== building the core for $python311"
  cmake -S . -B build/py311 -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$python311" >/dev/null
  cmake --build build/py311 --target _core -j"$(nproc)"
fi
# The missing ones all at once (each mostly waits on the download and the unpacking), each into
# its own log, printed if it fails.
mkdir -p build
pids=()
names=()
for v in "${VERSIONS[@]}"; do
  venv=build/venv-bpy-$v
  if [[ -x $venv/bin/python ]] && "$venv/bin/python" -c "import bpy, pytest" 2>/dev/null; then
    continue
  fi
  echo "== bpy $v into $venv"
  ("$python311" -m venv --clear "$venv" &&
    "$venv/bin/python" -m pip install -q --disable-pip-version-check "bpy==$v" "numpy<2" pytest) \
    >"build/venv-bpy-$v.log" 2>&1 &
  pids+=($!)
  names+=("$v")
done
failed=0
for i in "${!pids[@]}"; do
  if ! wait "${pids[i]}"; then
    echo "== bpy ${names[i]}: the install failed (build/venv-bpy-${names[i]}.log):"
    cat "build/venv-bpy-${names[i]}.log"
    failed=1
  fi
done
exit "$failed"
