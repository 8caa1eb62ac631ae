"""`lanteri.measure` and `lanteri measure` against an independent numpy computation.

The heads are ICT-FaceKit samples (meshgen.head_scan) with exact landmarks: every named landmark
is an ICT vertex. From model.json's multi_pie_68 (meshgen.MULTI_PIE_68): inner eye corners 39
(right) / 42 (left), outer 36 / 45, brow mids 19 / 24, nose bridge 27, nose tip 30, nose wings
31 / 35, mouth corners 48 / 54; the chin tip is the pogonion (meshgen.pogonion). The ear bases
have no Multi-PIE index (meshgen's 0 / 16 are the ends of the jaw line, on the cheek): EAR_BASES
are the neutral mesh's vertices nearest (-7.8, 0, 0.3) and (7.8, 0, 0.3) cm, the front of each
ear at the height of the ear canal, where the tragus meets the cheek (a mirror-symmetric pair).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import lanteri
import meshgen
from conftest import shared_or_skip

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "build" / "cli" / "lanteri"
EAR_BASES = {"ear_base_r": 7567, "ear_base_l": 6840}  # ICT vertices, see the module docstring

# Section 3.1: (eye corners, the three landmarks of the plane) per measure.
DEPTH = {
    "A": ("inner_eye_corner", ("brow_mid_l", "brow_mid_r", "chin_tip")),
    "B": ("outer_eye_corner", ("brow_mid_l", "brow_mid_r", "chin_tip")),
    "C": ("inner_eye_corner", ("nose_bridge", "mouth_corner_l", "mouth_corner_r")),
    "D": ("outer_eye_corner", ("nose_bridge", "mouth_corner_l", "mouth_corner_r")),
}


def ict_scan(seed, **kwargs):
    V, F, landmarks = shared_or_skip(meshgen.head_scan, 30000, seed=seed, **kwargs)
    return V, F, {**landmarks, **EAR_BASES}


@pytest.fixture(scope="module", params=[(3, {}), (7, {"pose": True, "scale": 10.0}), (11, {})],
                ids=["seed3-cm", "seed7-posed-mm", "seed11-cm"])
def scan(request):
    seed, kwargs = request.param
    return ict_scan(seed, **kwargs)


def numpy_depths(V, landmarks):
    """A-D by the triple product: |det(q - p0, q - p1, q - p2)| / (2 * triangle area) / ears."""
    P = {name: V[i] for name, i in landmarks.items()}
    ears = np.linalg.norm(P["ear_base_l"] - P["ear_base_r"])
    out = {}
    for name, (corner, plane) in DEPTH.items():
        q = 0.5 * (P[corner + "_l"] + P[corner + "_r"])
        p0, p1, p2 = (P[k] for k in plane)
        volume = abs(np.linalg.det(np.stack([q - p0, q - p1, q - p2])))
        twice_area = np.linalg.norm(np.cross(p1 - p0, p2 - p0))
        out[name] = volume / twice_area / ears
    return out


def numpy_planes(V, F, labels):
    """Eq. 1 planes per label, the angles between labels sharing an edge, and the flatness."""
    cross = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])  # 2 A_t n_t
    area = 0.5 * np.linalg.norm(cross, axis=1)
    centroid = V[F].mean(axis=1)
    ids = np.unique(labels[labels >= 0])
    n = {r: cross[labels == r].sum(0) / np.linalg.norm(cross[labels == r].sum(0)) for r in ids}
    c = {r: (area[labels == r, None] * centroid[labels == r]).sum(0) / area[labels == r].sum()
         for r in ids}
    edges = {}
    for f, face in enumerate(F):
        for k in range(3):
            key = tuple(sorted((face[k], face[(k + 1) % 3])))
            edges.setdefault(key, set()).add(labels[f])
    pairs = sorted({(a, b) for s in edges.values() for a in s for b in s if 0 <= a < b})
    angles = np.array([np.degrees(np.arccos(np.clip(n[a] @ n[b], -1, 1))) for a, b in pairs])
    d2 = [((V[np.unique(F[labels == r])] - c[r]) @ n[r]) ** 2 for r in ids]
    flatness = np.sqrt(np.concatenate(d2).mean())
    return pairs, angles, flatness


def octant_labels(V, F):
    """A deterministic labelling: the octant of each face's centroid around the mean."""
    d = V[F].mean(axis=1) - V.mean(axis=0)
    return ((d[:, 0] > 0) * 4 + (d[:, 1] > 0) * 2 + (d[:, 2] > 0)).astype(np.int32)


def test_eye_socket_depth_matches_numpy(scan):
    V, F, landmarks = scan
    got = lanteri.measure(V, F, landmarks)
    expected = numpy_depths(V, landmarks)
    assert set(got["eye_socket"]) == set("ABCD")
    for name in "ABCD":
        assert abs(got["eye_socket"][name] - expected[name]) < 1e-6, name
    # Human heads: A-D of the order of Table 1's human row (0.069, 0.134, 0.094, 0.157).
    assert 0.02 < got["eye_socket"]["A"] < got["eye_socket"]["B"] < 0.4
    assert 0.02 < got["eye_socket"]["C"] < got["eye_socket"]["D"] < 0.4
    assert got["warnings"] == []


def test_lanteri_measurements_match_numpy(scan):
    V, F, landmarks = scan
    got = lanteri.measure(V, F, landmarks)["lanteri"]
    assert len(got) == 9
    for label, m in got.items():
        if m["kind"] == "distance":
            a, b = label.split(" (")[0].split(" - ")
            assert abs(m["value"] - np.linalg.norm(V[landmarks[a]] - V[landmarks[b]])) < 1e-9
        else:
            assert m["kind"] == "position"
            np.testing.assert_allclose(m["value"], V[landmarks[label.split(" ")[0]]], atol=1e-12)


def test_landmarks_as_points_snap_to_the_same_measures(scan):
    V, F, landmarks = scan
    by_index = lanteri.measure(V, F, landmarks)
    by_point = lanteri.measure(V, F, {k: V[i].tolist() for k, i in landmarks.items()})
    for name in "ABCD":
        assert abs(by_point["eye_socket"][name] - by_index["eye_socket"][name]) < 1e-9


def test_depths_are_invariant_to_pose_and_units():
    V, F, landmarks = ict_scan(5, noise=0)
    R = np.linalg.qr(np.random.default_rng(0).standard_normal((3, 3)))[0]
    moved = (V @ R.T) * 1000 + [3, -2, 7]
    a = lanteri.measure(V, F, landmarks)["eye_socket"]
    b = lanteri.measure(moved, F, landmarks)["eye_socket"]
    for name in "ABCD":
        assert abs(a[name] - b[name]) < 1e-9 * a[name] * 1e3


def test_change_from_a_reference_matches_numpy(scan):
    V0, F, landmarks = scan
    rng = np.random.default_rng(1)
    diag = meshgen.bounding_box_diagonal(V0)
    # A stand-in for a stylization: a smooth push of the face plus noise that flips some faces.
    V1 = V0 + 0.01 * diag * np.sin(V0 / diag * 9.0) + rng.normal(0, 2e-3 * diag, V0.shape)
    labels = octant_labels(V0, F)
    got = lanteri.measure(V1, F, landmarks, reference=V0, labels=labels)
    change = got["change"]

    before, after = numpy_depths(V0, landmarks), numpy_depths(V1, landmarks)
    for name in "ABCD":
        assert abs(got["reference"]["eye_socket"][name] - before[name]) < 1e-6
        assert abs(change["eye_socket"][name] - (after[name] / before[name] - 1)) < 1e-6

    d = np.linalg.norm(V1 - V0, axis=1) / diag
    assert abs(change["displacement"]["rms"] - np.sqrt((d**2).mean())) < 1e-9
    assert abs(change["displacement"]["max"] - d.max()) < 1e-9

    def normals(V):
        return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])

    flipped = np.einsum("ij,ij->i", normals(V0), normals(V1)) < 0
    assert change["flipped"]["faces"] == np.count_nonzero(flipped) > 0

    pairs, a0, flat0 = numpy_planes(V0, F, labels)
    _, a1, flat1 = numpy_planes(V1, F, labels)
    assert got["planes"]["adjacent_pairs"] == len(pairs) and got["planes"]["regions"] == 8
    assert abs(got["planes"]["mean_angle_deg"] - a1.mean()) < 1e-6
    assert abs(change["planes"]["mean_angle_change_deg"] - (a1 - a0).mean()) < 1e-6
    assert abs(change["planes"]["mean_abs_angle_change_deg"] - np.abs(a1 - a0).mean()) < 1e-6
    assert abs(change["planes"]["flatness_before"] - flat0 / diag) < 1e-9
    assert abs(change["planes"]["flatness_after"] - flat1 / diag) < 1e-9
    for region in change["planes"]["regions"]:  # each plane's rotation, by Eq. 1 on both
        r = region["label"]
        n0, n1 = (normals(V)[labels == r].sum(0) for V in (V0, V1))
        expected = np.degrees(np.arccos(np.clip(n0 @ n1 / np.linalg.norm(n0) / np.linalg.norm(n1),
                                                -1, 1)))
        assert abs(region["rotation_deg"] - expected) < 1e-6
    assert abs(sum(r["area_share"] for r in change["planes"]["regions"]) - 1) < 1e-12


def test_the_reference_itself_changes_nothing(head_scan):
    V, F, landmarks = head_scan
    got = lanteri.measure(V, F, {**landmarks, **EAR_BASES}, reference=V, labels=octant_labels(V, F))
    c = got["change"]
    assert all(abs(x) < 1e-12 for x in c["eye_socket"].values())
    assert all(abs(x) < 1e-12 for x in c["lanteri"].values()) and len(c["lanteri"]) == 9
    assert c["displacement"] == {"rms": 0.0, "max": 0.0}
    assert c["flipped"]["faces"] == 0 and c["flipped"]["well_shaped_faces"] > len(F) // 2
    assert abs(c["planes"]["mean_abs_angle_change_deg"]) < 1e-9


def test_missing_landmarks_are_reported_not_guessed(builtin_head):
    V, F, landmarks = builtin_head
    partial = {k: v for k, v in landmarks.items() if not k.startswith("ear_base")}
    got = lanteri.measure(V, F, partial)
    assert got["eye_socket"] == {} and len(got["warnings"]) == 4
    assert "ear_base_l" in got["warnings"][0]


def test_bad_inputs_raise_clear_errors(builtin_head):
    V, F, landmarks = builtin_head
    with pytest.raises(ValueError, match="reference"):
        lanteri.measure(V, F, landmarks, reference=V[:-1])
    with pytest.raises(ValueError, match="one region per face"):
        lanteri.measure(V, F, landmarks, labels=np.zeros(3, dtype=np.int32))
    with pytest.raises(lanteri.InputError, match="not a region"):
        lanteri.measure(V, F, landmarks, labels=np.full(len(F), -5, dtype=np.int32))
    with pytest.raises(ValueError, match="unknown landmark"):
        lanteri.measure(V, F, {"nose": 3})


@pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")
def test_cli_measure_agrees_with_python(tmp_path):
    V0, F, landmarks = ict_scan(3)
    V1 = V0 * 1.0
    V1[:, 2] -= 0.3 * np.exp(-(((V0[:, 1] - 3.4) / 0.7) ** 2))  # push the eye line back
    lanteri.save_mesh(tmp_path / "before.ply", V0, F)
    lanteri.save_mesh(tmp_path / "after.ply", V1, F)
    V0, _ = lanteri.load_mesh(tmp_path / "before.ply")  # the files' float32 positions
    V1, _ = lanteri.load_mesh(tmp_path / "after.ply")
    labels = octant_labels(V0, F)
    (tmp_path / "labels.json").write_text(json.dumps({"labels": labels.tolist()}))
    points = {k: V0[i].tolist() for k, i in landmarks.items()}
    # Both landmark formats: the plain one and the template engineer's {"position": ...}.
    (tmp_path / "lm.json").write_text(json.dumps(points))
    (tmp_path / "lm2.json").write_text(json.dumps({k: {"position": p, "vertex": 0}
                                                   for k, p in points.items()}))
    expected = lanteri.measure(V1, F, points, reference=V0, labels=labels)
    for lm in ("lm.json", "lm2.json"):
        p = subprocess.run([str(CLI), "measure", tmp_path / "after.ply", "--landmarks",
                            tmp_path / lm, "--reference", tmp_path / "before.ply", "--labels",
                            tmp_path / "labels.json", "--json"], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        got = json.loads(p.stdout)
        assert got["eye_socket"] == pytest.approx(expected["eye_socket"], abs=1e-12)
        assert got["change"]["eye_socket"]["A"] > 0.01  # the bump deepened the sockets
        assert got["change"]["lanteri"] == pytest.approx(expected["change"]["lanteri"])
        assert got["change"]["planes"] == pytest.approx(expected["change"]["planes"])
    text = subprocess.run([str(CLI), "measure", tmp_path / "after.ply", "--landmarks",
                           tmp_path / "lm.json", "--reference", tmp_path / "before.ply"],
                          capture_output=True, text=True)
    assert text.returncode == 0 and "eye-socket depth" in text.stdout and " A " in text.stdout


@pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")
@pytest.mark.parametrize("args, code, message", [
    (["measure"], 2, "no INPUT"),
    (["measure", "x.ply"], 2, "--landmarks"),
    (["measure", "x.ply", "--landmarks"], 2, "needs a value"),
    (["measure", "x.ply", "--bogus"], 2, "unknown option"),
    (["measure", "/nonexistent.ply", "--landmarks", "/nonexistent.json"], 3, "nonexistent"),
])
def test_cli_measure_errors(args, code, message):
    p = subprocess.run([str(CLI), *args], capture_output=True, text=True)
    assert p.returncode == code and message in p.stderr and len(p.stderr.splitlines()) == 1


@pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")
def test_cli_measure_rejects_a_reference_with_other_faces(tmp_path, builtin_head):
    V, F, landmarks = builtin_head
    lanteri.save_mesh(tmp_path / "a.ply", V, F)
    lanteri.save_mesh(tmp_path / "b.ply", V, F[:, ::-1])
    (tmp_path / "lm.json").write_text(json.dumps({k: V[i].tolist() for k, i in landmarks.items()}))
    p = subprocess.run([str(CLI), "measure", tmp_path / "a.ply", "--landmarks", tmp_path / "lm.json",
                        "--reference", tmp_path / "b.ply"], capture_output=True, text=True)
    assert p.returncode == 3 and "faces" in p.stderr
    help_text = subprocess.run([str(CLI), "measure", "--help"], capture_output=True, text=True)
    for flag in ("--landmarks", "--reference", "--labels", "--json"):
        assert flag in help_text.stdout
