#!/usr/bin/env bash
# Builds build/lanteri-<version>.zip: the package addon/lanteri with its compiled _core (CPython
# 3.11, Linux x86-64), blender_manifest.toml and the README (the manual the add-on opens), in one
# top-level folder "lanteri/". The same zip
# installs on Blender 3.4+ as a legacy add-on (Preferences > Add-ons > Install...) and on 4.2+ as
# an extension (Preferences > Get Extensions > Install from Disk...).
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(sed -n 's/^version = "\(.*\)"$/\1/p' addon/lanteri/blender_manifest.toml)
core=(addon/lanteri/_core.cpython-311-*.so)
[[ -e "${core[0]}" ]] || { echo "no addon/lanteri/_core.cpython-311-*.so: build first (scripts/setup.sh)" >&2; exit 1; }
mkdir -p build
/usr/bin/python3 - "$version" <<'PY'
import os, sys, zipfile
version = sys.argv[1]
target = f"build/lanteri-{version}.zip"
temporary = target + ".part"
with zipfile.ZipFile(temporary, "w", zipfile.ZIP_DEFLATED) as archive:
    for folder, dirs, files in os.walk("addon/lanteri"):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith((".pyc", ".part")) or (name.startswith("_core") and "311" not in name):
                continue
            path = os.path.join(folder, name)
            archive.write(path, os.path.relpath(path, "addon"))
    archive.write("README.md", "lanteri/README.md")  # the manual (Help > Lanteri > Lanteri Manual)
os.replace(temporary, target)
print(f"wrote {target} ({os.path.getsize(target) // 1024} KiB)")
PY
