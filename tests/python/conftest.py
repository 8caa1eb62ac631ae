"""Shared fixtures: meshes the project makes, and realistic scans made from ../shared."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
# LANTERI_ADDON_DIR: another build of the package (scripts/sanitize.sh points it at build-asan/).
sys.path.insert(0, os.environ.get("LANTERI_ADDON_DIR", str(HERE.parents[1] / "addon")))

import lanteri  # noqa: E402
import meshgen  # noqa: E402


def shared_or_skip(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except meshgen.SharedDataMissing as error:
        pytest.skip(str(error))


@pytest.fixture(scope="session")
def builtin_head():
    V, F, landmarks = lanteri.builtin_head(5)
    return V, F, landmarks


@pytest.fixture(scope="session")
def head_scan():
    """A 30k-vertex ICT head, re-triangulated, with noise, and its exact landmarks."""
    return shared_or_skip(meshgen.head_scan, 30000, seed=3)


@pytest.fixture(scope="session")
def posed_scan():
    """Another identity in a random pose, in mm (x10), with the back of the head cut off."""
    return shared_or_skip(meshgen.head_scan, 30000, seed=7, pose=True, scale=10.0, cut=True)


@pytest.fixture(scope="session")
def bunny():
    V, F = shared_or_skip(meshgen.model_mesh, "stanford-bunny")
    return V, F


@pytest.fixture(scope="session")
def fandisk():
    V, F = shared_or_skip(meshgen.model_mesh, "fandisk")
    return V, F


def region_plane_angles(stylizer) -> np.ndarray:
    """Angles (degrees) between adjacent region planes, after the current update."""
    n = np.asarray(stylizer.region_normals_current)
    pairs = stylizer.abstraction.adjacency
    cos = np.clip(np.sum(n[pairs[:, 0]] * n[pairs[:, 1]], axis=1), -1, 1)
    return np.degrees(np.arccos(cos))


def face_normals(V, F) -> np.ndarray:
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
