"""Runs the add-on's tests inside Blender (after Molecular Nodes' tests/run.py):

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- [pytest args]
    build/venv-bpy-4.2.23/bin/python tests/blender/run.py [pytest args]   # the bpy module

Everything after ``--`` (the Blender binary) or after the script (the ``bpy`` module from the
package index, in a virtual environment made by scripts/setup.sh) goes to pytest (e.g.
``-k live -s``); the exit code is pytest's.
Blender 3.4.1 on Debian runs the system Python 3.11, so Debian's python3-pytest is importable;
/usr/lib/python3/dist-packages is added in case a build does not list it.
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "addon"))

try:
    import pytest
except ImportError:
    sys.path.append("/usr/lib/python3/dist-packages")
    import pytest

import bpy  # noqa: E402  (the Blender binary has it already; the bpy module loads here)

if "--" in sys.argv:
    args = sys.argv[sys.argv.index("--") + 1:]
elif os.path.basename(bpy.app.binary_path or "").startswith("blender"):
    args = []  # the Blender binary without "--": its own flags are not pytest's
else:
    args = sys.argv[1:]
# -p no:cacheprovider: do not write .pytest_cache into the repository
code = pytest.main([HERE, "-p", "no:cacheprovider", *args])
if bpy.app.binary_path and os.path.basename(bpy.app.binary_path).startswith("blender"):
    sys.exit(int(code))
# The bpy module can crash while the interpreter tears it down (seen with 4.2 after every test
# had passed): the result is known by now, so leave without the teardown.
sys.stdout.flush()
sys.stderr.flush()
os._exit(int(code))
