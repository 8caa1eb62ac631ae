"""Fixtures of the in-Blender tests: every test starts from an empty file with the add-on
registered, and unregisters it afterwards (so a leaking register/unregister shows up)."""

import os
import sys

import bpy
import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))), "addon"))

import lanteri  # noqa: E402


@pytest.fixture(autouse=True)
def addon():
    bpy.ops.wm.read_homefile(use_empty=True)
    lanteri.register()
    yield lanteri
    lanteri.unregister()
    bpy.ops.wm.read_homefile(use_empty=True)


@pytest.fixture
def head():
    """The built-in head (subdivisions 5, ~9k vertices) as the active object."""
    from lanteri.blender import operators

    return operators.add_head(bpy.context, 5)


@pytest.fixture
def segmented(head):
    head.lanteri.method = "VSA"  # a chosen number of planes (the face template has 32)
    head.lanteri.region_count = 16
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error
    return head


def coords(mesh):
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co


def key_coords(obj, name):
    block = obj.data.shape_keys.key_blocks[name]
    co = np.empty(len(block.data) * 3, dtype=np.float32)
    block.data.foreach_get("co", co)
    return co


def evaluated_coords(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return coords(obj.evaluated_get(depsgraph).data)


def blender_command(script, *args):
    """The command that runs ``script`` in a fresh Blender like this one: the Blender binary
    (``-b --factory-startup``), or, for the ``bpy`` module from the package index, this Python
    (whose script imports bpy itself)."""
    if bpy.app.binary_path and os.path.basename(bpy.app.binary_path).startswith("blender"):
        return [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1",
                "--python", str(script), "--", *args]
    return [sys.executable, str(script), *args]
