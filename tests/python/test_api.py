"""The Python facade: argument checking, mesh validation messages, files."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import lanteri

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
TRI_F = np.array([[0, 1, 2], [1, 3, 2]], np.int32)


def test_import_needs_no_blender():
    import sys

    assert "bpy" not in sys.modules
    assert lanteri.CORE_ERROR is None
    assert set(lanteri.LANDMARK_NAMES) >= {"nose_tip", "chin_tip", "inner_eye_corner_l"}


@pytest.mark.parametrize(
    "V, F, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), np.int32), "empty"),
        (TRI, np.array([[0, 1, 7]], np.int32), "uses vertex 7"),
        (TRI, np.array([[0, -1, 2]], np.int32), "uses vertex -1"),
        (np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]], np.int32), "NaN"),
        (np.array([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]], np.int32), "infinite"),
    ],
)
def test_unusable_input_is_refused_with_a_sentence(V, F, message):
    for call in (lanteri.check_mesh, lambda V, F: lanteri.segment_vsa(V, F, 1)):
        with pytest.raises(lanteri.InputError, match=message):
            call(V, F)


def test_shapes_and_dtypes():
    with pytest.raises(ValueError, match="#V by 3"):
        lanteri.check_mesh(np.zeros((4, 2)), TRI_F)
    with pytest.raises(ValueError, match="triangles"):
        lanteri.check_mesh(TRI, np.array([[0, 1, 2, 3]]))
    with pytest.raises(ValueError, match="integer"):
        lanteri.check_mesh(TRI, TRI_F.astype(float))
    with pytest.raises(ValueError, match="one region per face"):
        lanteri.abstract(TRI, TRI_F, [0])
    with pytest.raises(ValueError, match="regions"):
        lanteri.segment_vsa(TRI, TRI_F, regions=0)
    with pytest.raises(lanteri.InputError, match="between 1 and 2"):
        lanteri.segment_vsa(TRI, TRI_F, regions=3)


def test_report_counts_defects():
    # Three faces on edge (0, 1); a zero-area face apart; two loose vertices; a bowtie at 0.
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [5, 5, 5], [2, 2, 2],
                  [3, 0, 0], [4, 0, 0], [5, 0, 0], [-1, -1, 0], [-1, 1, 0]], float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [7, 8, 9], [0, 10, 11]], np.int32)
    r = lanteri.check_mesh(V, F)
    assert r["nonmanifold_edges"] == 1
    assert r["degenerate_faces"] == 1
    assert r["loose_vertices"] == 2
    assert r["components"] == 3
    assert r["nonmanifold_vertices"] >= 1
    assert not r["manifold"]
    assert any("non-manifold" in w for w in r["warnings"])
    # Separate parts and loose vertices need no action: notes, not warnings.
    assert not any("separate parts" in w or "loose vertices" in w for w in r["warnings"])
    assert r["notes"] == ["3 separate parts (loose pieces): no plane spans two of them",
                          "2 loose vertices used by no face (not moved)"]


def test_two_parts_need_two_regions():
    V = np.vstack([TRI, TRI + [5, 0, 0]])
    F = np.vstack([TRI_F, TRI_F + 4]).astype(np.int32)
    assert lanteri.check_mesh(V, F)["components"] == 2
    with pytest.raises(lanteri.InputError, match="separate parts"):
        lanteri.segment_vsa(V, F, regions=1)
    labels = lanteri.segment_vsa(V, F, regions=2)
    assert labels[0] == labels[1] != labels[2] == labels[3]


def test_polygons_are_triangulated_in_order(tmp_path):
    path = tmp_path / "quads.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n")
    V, F = lanteri.load_mesh(path)
    assert V.shape == (6, 3)
    assert F.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]


@pytest.mark.parametrize("ext", ["ply", "obj"])
def test_save_and_load_round_trip(tmp_path, builtin_head, ext):
    V, F, _ = builtin_head
    path = tmp_path / f"head.{ext}"
    lanteri.save_mesh(path, V, F, regions=np.arange(len(F)) % 7 if ext == "ply" else None)
    V2, F2 = lanteri.load_mesh(path)
    assert (F2 == F).all()
    assert np.abs(V2 - V).max() < 1e-5 * np.abs(V).max()


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(lanteri.InputError, match="cannot open"):
        lanteri.load_mesh(tmp_path / "missing.obj")
    (tmp_path / "x.dae").write_text("<collada/>")
    with pytest.raises(lanteri.InputError, match="OBJ, PLY, STL or OFF"):
        lanteri.load_mesh(tmp_path / "x.dae")


def test_degenerate_faces_do_not_make_nans(builtin_head):
    V, F, _ = builtin_head
    V = V.copy()
    a, b, c = F[100]
    V[c] = 0.5 * (V[a] + V[b])  # face 100 collapses to a segment
    labels = np.asarray(lanteri.segment_vsa(V, F, regions=12))
    # VSA never seeds a region at a face of no area (its error is 0 under every plane, so it would
    # keep a region of itself, a plane whose anchors lie on one line).
    assert np.count_nonzero(labels == labels[100]) > 1
    s = lanteri.Stylizer(V, F, labels)
    s.set_params(exaggeration=1.6)
    assert np.isfinite(s.update()).all()
    assert any("degenerate" in w for w in s.warnings)


@pytest.mark.parametrize("subdivisions", [2, 9, 30, -1, 2.5, 2**40])
def test_builtin_head_refuses_subdivisions_outside_its_range(subdivisions):
    with pytest.raises(ValueError, match="from 3 to 8"):
        lanteri.builtin_head(subdivisions)


def _interpreter_with_numpy_2():
    """A Python 3 on PATH, other than this one, that has numpy 2 (pip's numpy is 2 now)."""
    import shutil
    import subprocess
    import sys

    for name in ("python3", "python3.11"):
        exe = shutil.which(name)
        if not exe or os.path.realpath(exe) == os.path.realpath(sys.executable):
            continue
        probe = subprocess.run([exe, "-c", "import sys, numpy; print(sys.version_info[:2] == "
                                f"{tuple(sys.version_info[:2])!r} and int(numpy.__version__"
                                ".split('.')[0]) >= 2)"], capture_output=True, text=True)
        if probe.stdout.strip() == "True":
            return exe
    return None


def test_under_numpy_2_the_arrays_are_right_or_the_core_says_why_not():
    """pybind11 2.10 (Debian 12) builds read numpy 2 arrays through numpy 1's layouts: labels came
    back all -1 and Landmark() crashed Python. Either the labels are right, or the import says
    what to do."""
    import subprocess

    exe = _interpreter_with_numpy_2()
    if exe is None:
        pytest.skip("no other Python 3.11 with numpy 2 on PATH")
    V, F, _ = lanteri.builtin_head(3)
    expected = np.asarray(lanteri.segment_vsa(V, F, 12))
    script = ("import sys, numpy as np; sys.path.insert(0, sys.argv[1]); import lanteri\n"
              "try:\n V, F, _ = lanteri.builtin_head(3)\n"
              "except ImportError as e:\n print('refused:', e); raise SystemExit\n"
              "lanteri._core.Landmark('nose_tip', vertex=3)\n"
              "print(' '.join(map(str, lanteri.segment_vsa(V, F, 12))))\n")
    out = subprocess.run([exe, "-c", script, str(Path(lanteri.__file__).parent.parent)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("refused:"):
        assert "numpy 2" in out.stdout and "pip install 'numpy<2'" in out.stdout, out.stdout
    else:
        assert np.array_equal(np.array(out.stdout.split(), int), expected)
