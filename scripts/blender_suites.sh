#!/usr/bin/env bash
# The add-on's headless suite on every targeted Blender: Debian's `blender` and the bpy module of
# each version scripts/bpy_venvs.sh made, as many at a time as the machine has cores (each suite
# keeps about one core busy: two at once took as long as one). Each suite's output goes to
# build/blender-suites/<name>.log and is printed whole, in order, when all have ended; the run
# fails if any suite did.
#   scripts/blender_suites.sh [pytest args]   e.g. -q, -k live
set -euo pipefail
cd "$(dirname "$0")/.."
logs=build/blender-suites
mkdir -p "$logs"
rm -f "$logs"/*.log "$logs"/*.rc

names=(blender)
# Each suite's command, to which the arguments are appended (its words split; they hold no spaces).
commands=("blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py --")
for python in $(scripts/bpy_venvs.sh --list); do
  version=${python#build/venv-bpy-}
  names+=("bpy-${version%%/*}")
  commands+=("$python tests/blender/run.py")
done

# Lane k runs suites k, k + lanes, ... one after another.
lanes=$(nproc)
echo "== Blender tests (headless): ${names[*]}, $lanes at a time"
for ((lane = 0; lane < lanes; ++lane)); do
  (
    for ((i = lane; i < ${#names[@]}; i += lanes)); do
      rc=0
      ${commands[i]} "$@" >"$logs/${names[i]}.log" 2>&1 || rc=$?
      echo "$rc" >"$logs/${names[i]}.rc"
    done
  ) &
done
wait

failed=0
for i in "${!names[@]}"; do
  echo "== Blender tests (headless, ${names[i]})"
  cat "$logs/${names[i]}.log"
  rc=$(cat "$logs/${names[i]}.rc" 2>/dev/null || echo 1)
  if [[ "$rc" != 0 ]]; then
    echo "== ${names[i]}: the suite failed (exit code $rc)"
    failed=1
  fi
done
exit "$failed"
