"""Segmentation (VSA) and the abstracted mesh through the Python API, on the bunny, fandisk,
an ICT head scan and the built-in bust."""

from __future__ import annotations

import numpy as np
import pytest

import lanteri


@pytest.fixture(params=["bunny", "fandisk", "head_scan", "posed_scan", "builtin_head"])
def mesh(request):
    V, F, *_ = request.getfixturevalue(request.param)
    return V, F


def face_adjacency(F: np.ndarray) -> np.ndarray:
    """Pairs of faces sharing a manifold edge."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    faces = np.tile(np.arange(len(F)), 3)
    key = e[:, 0].astype(np.int64) * (F.max() + 1) + e[:, 1]
    order = np.argsort(key, kind="stable")
    key, faces = key[order], faces[order]
    same = np.flatnonzero(key[1:] == key[:-1])
    return np.stack([faces[same], faces[same + 1]], axis=1)


def components_per_label(labels: np.ndarray, pairs: np.ndarray) -> dict:
    parent = np.arange(len(labels))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in pairs[labels[pairs[:, 0]] == labels[pairs[:, 1]]]:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([find(f) for f in range(len(labels))])
    return {int(r): len(set(roots[labels == r])) for r in np.unique(labels)}


def test_vsa_covers_every_face_with_connected_regions(mesh):
    V, F = mesh
    labels = lanteri.segment_vsa(V, F, regions=24)
    assert labels.shape == (len(F),) and labels.min() == 0 and labels.max() == 23
    assert len(np.unique(labels)) == 24
    assert set(components_per_label(labels, face_adjacency(F)).values()) == {1}


def test_vsa_is_deterministic_and_scale_invariant(mesh):
    V, F = mesh
    labels = lanteri.segment_vsa(V, F, regions=24, seed=5)
    assert (labels == lanteri.segment_vsa(V, F, regions=24, seed=5)).all()
    assert (labels == lanteri.segment_vsa(V * 1e-3, F, regions=24, seed=5)).all()
    assert (labels == lanteri.segment_vsa(V * 1e3, F, regions=24, seed=5)).all()


def test_coarse_triangles_do_not_flip_in_their_plane(mesh):
    V, F = mesh
    a = lanteri.abstract(V, F, lanteri.segment_vsa(V, F, regions=24))
    P = a.anchor_positions
    T = a.coarse_triangles
    n = np.cross(P[T[:, 1]] - P[T[:, 0]], P[T[:, 2]] - P[T[:, 0]])
    along = np.sum(n * a.region_normals[a.coarse_triangle_regions], axis=1)
    assert (along > 0).all(), f"{(along <= 0).sum()} of {len(T)} coarse triangles flipped"
    # Every region is displayed.
    assert set(a.coarse_triangle_regions) == set(range(a.region_count))


def test_anchors_lie_on_borders_and_corners_are_anchors(mesh):
    V, F = mesh
    a = lanteri.abstract(V, F, lanteri.segment_vsa(V, F, regions=24))
    border_vertices = set()
    for b in a.borders:
        border_vertices.update(b.vertices)
    assert set(a.anchors.tolist()) <= border_vertices
    assert set(a.corners) <= set(a.anchors.tolist())
    assert all(len(r) >= 3 for r in a.region_anchors)
    assert np.allclose(np.linalg.norm(a.region_normals, axis=1), 1.0)


def test_fandisk_borders_follow_its_creases(fandisk):
    V, F = fandisk
    labels = lanteri.segment_vsa(V, F, regions=24)
    pairs = face_adjacency(F)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    dihedral = np.degrees(np.arccos(np.clip(np.sum(n[pairs[:, 0]] * n[pairs[:, 1]], 1), -1, 1)))
    sharp = dihedral > 30
    border = labels[pairs[:, 0]] != labels[pairs[:, 1]]
    share_border, share_all = sharp[border].mean(), sharp.mean()
    assert share_border > 5 * share_all, (share_border, share_all)


def test_abstraction_size_suits_the_solve(head_scan):
    V, F, _ = head_scan
    a = lanteri.abstract(V, F, lanteri.segment_vsa(V, F, regions=24))
    # The paper's abstracted meshes have fewer than 100 vertices for 32 planes.
    assert 40 <= len(a.anchors) <= 150
    assert a.anchor_fixed.any() and not a.anchor_fixed.all()  # the open neck and eyes are fixed


def test_vsa_reports_progress_and_cancels(builtin_head):
    V, F, _ = builtin_head
    seen = []
    labels = lanteri.segment_vsa(V, F, 24, progress=lambda f, stage: seen.append(f) or True)
    assert seen[0] == 0 and seen[-1] == 1 and np.all(np.diff(seen) >= 0) and len(seen) > 24
    assert np.array_equal(labels, lanteri.segment_vsa(V, F, 24))
    with pytest.raises(lanteri.Cancelled):
        lanteri.segment_vsa(V, F, 24, progress=lambda f, stage: f < 0.5)
    with pytest.raises(ValueError, match="progress must be a function"):
        lanteri.segment_vsa(V, F, 24, progress="yes")


def test_labels_carry_over_to_a_finer_sampling_of_the_surface():
    """meshgen.transfer_labels, which bench/bench_look.py uses to compare resolutions on one
    segmentation: the built-in bust's VSA regions at 9k vertices carried onto the 36k one keep
    one connected patch each and agree with the face-centroid-nearest source label on nearly all
    of the area."""
    import meshgen

    V0, F0, _ = lanteri.builtin_head(5)
    V1, F1, _ = lanteri.builtin_head(6)
    L0 = np.asarray(lanteri.segment_vsa(V0, F0, regions=16))
    L1 = meshgen.transfer_labels(V0, F0, L0, V1, F1)
    assert sorted(np.unique(L1)) == sorted(np.unique(L0))
    assert set(components_per_label(L1, face_adjacency(F1)).values()) == {1}
    # Against a brute-force nearest centroid on a sample, weighted by area.
    C0, C1 = V0[F0].mean(axis=1), V1[F1].mean(axis=1)
    sample = np.random.default_rng(0).choice(len(F1), 400, replace=False)
    brute = L0[[int(np.argmin(np.sum((C0 - C1[f]) ** 2, axis=1))) for f in sample]]
    area = 0.5 * np.linalg.norm(np.cross(V1[F1[:, 1]] - V1[F1[:, 0]], V1[F1[:, 2]] - V1[F1[:, 0]]),
                                axis=1)[sample]
    assert np.sum(area * (brute == L1[sample])) / area.sum() > 0.97
