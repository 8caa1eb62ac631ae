"""Hostile and broken input, each kind once: the catalogue in docs/bad_input.md, as tests.

Every test generates its own input, is named ``test_<id>`` after its row in the catalogue, and
checks what the user gets: an exit code and a one-line message from the CLI, or an exception with
a sentence from Python; never a crash, a hang or a silently wrong result. Cases that could crash
run in a subprocess, so a regression fails the test instead of killing the run.
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import lanteri

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("LANTERI_CLI", ROOT / "build" / "cli" / "lanteri"))
CATALOGUE = ROOT / "docs" / "bad_input.md"
needs_cli = pytest.mark.skipif(not CLI.exists(), reason=f"{CLI} is not built")


def cli(*args, timeout=60, limit_file_bytes=None):
    def limit():
        if limit_file_bytes is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_file_bytes, limit_file_bytes))

    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, preexec_fn=limit)


def refused(p, code, *needles):
    """The CLI exited with `code` and one `lanteri: ...` line on stderr holding every needle."""
    lines = p.stderr.strip().splitlines()
    assert p.returncode == code, (p.returncode, p.stderr)
    assert len(lines) == 1 and lines[0].startswith("lanteri: "), p.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def in_subprocess(code: str, timeout=120):
    """Runs Python code with the package importable; returns the CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, env=env)


def grid(n=60):
    """An open, flat n x n grid of squares split in two, in float32 precision (as a file holds)."""
    xs = np.linspace(-1, 1, n)
    X, Y = np.meshgrid(xs, xs)
    V = np.c_[X.ravel(), Y.ravel(), np.zeros(n * n)].astype(np.float32).astype(np.float64)
    a = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    F = np.r_[np.c_[a, a + 1, a + n + 1], np.c_[a, a + n + 1, a + n]].astype(np.int32)
    return V, F


def write_obj(path: Path, V, F):
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in V.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F.tolist()]
    path.write_text("\n".join(lines) + "\n")


SQUARE_OBJ = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"


def ply_header(fmt="ascii", vertices=4, faces=2, face_list="list uchar int"):
    return (f"ply\nformat {fmt} 1.0\nelement vertex {vertices}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {faces}\n"
            f"property {face_list} vertex_indices\nend_header\n")


# ---------------------------------------------------------------------------------------------
# Crashes


@needs_cli
def test_flat_grid_cli(tmp_path):
    V, F = grid()
    write_obj(tmp_path / "grid.obj", V, F)
    for regions, seed in [(3, 3), (5, 3), (10, 3), (16, 3)]:  # each crashed in mark_domains
        p = cli("segment", tmp_path / "grid.obj", "--regions", regions, "--seed", seed,
                "-o", tmp_path / "out.ply")
        assert p.returncode == 0, (regions, seed, p.returncode, p.stderr)


def test_flat_grid_python():
    p = in_subprocess("""
        import numpy as np, lanteri, test_bad_input as t
        V, F = t.grid()
        for K in range(2, 14):
            for seed in range(5):
                labels = lanteri.segment_vsa(V, F, regions=K, seed=seed)
                lanteri.abstract(V, F, labels)
        s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=3, seed=3))
        s.set_params(exaggeration=1.5)
        assert np.isfinite(s.update()).all()
        print("ok")
    """)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr[-2000:]


def test_face_of_no_area_alone_as_a_region():
    V, F, _ = lanteri.builtin_head(5)
    V = V.copy()
    a, b, c = F[100]
    V[c] = 0.5 * (V[a] + V[b])  # face 100 collapses to a segment
    labels = np.asarray(lanteri.segment_vsa(V, F, regions=12))
    labels[100] = labels.max() + 1  # face sets may make it a region of its own
    s = lanteri.Stylizer(V, F, labels)
    s.set_params(exaggeration=1.6)
    out = s.update()
    assert np.isfinite(out).all()  # its three anchors on one line gave a zero normal: NaN
    assert any(f"region {labels[100]} has no area" in w for w in s.warnings)


def test_chord_tolerance_at_least_one():
    p = in_subprocess("""
        import numpy as np, lanteri
        V, F, _ = lanteri.builtin_head(4)
        V = np.round(V * 2) / 2  # vertex-snapped
        for K in (8, 24):
            labels = lanteri.segment_vsa(V, F, regions=K)
            for tol in (1.0, 2.0, 100.0):
                lanteri.abstract(V, F, labels, chord_tolerance=tol)
                s = lanteri.Stylizer(V, F, labels, chord_tolerance=tol)
                s.set_params(exaggeration=2.0)
                assert np.isfinite(s.update()).all()
        print("ok")
    """)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr[-2000:]
    V, F, _ = lanteri.builtin_head(4)
    labels = lanteri.segment_vsa(V, F, regions=8)
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(lanteri.InputError, match="chord_tolerance"):
            lanteri.abstract(V, F, labels, chord_tolerance=bad)


@pytest.mark.parametrize("iterations", [0, -5])
def test_vsa_max_iterations(iterations):
    V, F, _ = lanteri.builtin_head(4)
    with pytest.raises(lanteri.InputError, match="at least one iteration"):
        lanteri.segment_vsa(V, F, regions=8, max_iterations=iterations)


def test_stylizer_shared_by_two_threads():
    p = in_subprocess("""
        import threading, numpy as np, lanteri
        V, F, _ = lanteri.builtin_head(4)
        s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=12))
        refused, done = [0], []
        def work(offset):
            for i in range(150):
                try:
                    s.set_params(exaggeration=(i + offset) % 29 / 10)
                    P = s.update()
                    assert np.isfinite(P).all()
                except RuntimeError as e:
                    assert "another thread" in str(e)
                    refused[0] += 1
            done.append(offset)
        threads = [threading.Thread(target=work, args=(k,)) for k in (0, 7)]
        [t.start() for t in threads]
        [t.join() for t in threads]
        assert len(done) == 2
        s.set_params(exaggeration=1.0)
        assert np.isfinite(s.update()).all()
        print("ok", refused[0])
    """)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr[-2000:]


def test_segment_vsa_input_changed_by_another_thread():
    p = in_subprocess("""
        import threading, numpy as np, lanteri
        from lanteri import _core
        V, F, _ = lanteri.builtin_head(5)
        F = np.ascontiguousarray(F, np.int32)
        good, stop = F.copy(), []
        def scribble():
            rng = np.random.default_rng(0)
            while not stop:
                F[:] = rng.integers(-10**9, 10**9, F.shape, dtype=np.int32)
                F[:] = good
        t = threading.Thread(target=scribble)
        t.start()
        try:
            for _ in range(20):
                try:
                    _core.segment_vsa(V, F, 8, 0, 5)
                    _core.abstract(V, F, np.zeros(len(F), np.int32), 0.2)
                except ValueError:
                    pass  # a copy taken mid-scribble is refused whole, never read half-changed
        finally:
            stop.append(1)
            t.join()
        print("ok")
    """)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr[-2000:]


def test_uninitialised_stylizer():
    p = in_subprocess("""
        from lanteri import _core
        s = _core.Stylizer.__new__(_core.Stylizer)
        for use in (lambda: s.update(), lambda: s.set_params(exaggeration=1.0),
                    lambda: s.set_border(0, 1, 1.0), lambda: s.set_region(0, 0.5),
                    lambda: s.params, lambda: s.abstraction, lambda: s.anchors_current,
                    lambda: s.memory_bytes, lambda: s.warnings, lambda: s.measure_changes([[0, 0, 0]])):
            try:
                use()
                raise SystemExit("no error")
            except TypeError as e:
                assert "never set up" in str(e), e
        for cls in (_core.Abstraction, _core.BorderPolyline):
            empty = cls.__new__(cls)
            for name in (n for n in dir(cls) if not n.startswith("_")):
                try:
                    getattr(empty, name)
                    raise SystemExit(f"no error from {cls.__name__}.{name}")
                except TypeError as e:
                    assert "never set up" in str(e), e
        print("ok")
    """)
    assert p.returncode == 0 and "ok" in p.stdout, p.stderr[-2000:]


# ---------------------------------------------------------------------------------------------
# Hangs and unbounded memory


@needs_cli
def test_ply_without_end_header(tmp_path):
    (tmp_path / "x.ply").write_text(ply_header().replace("end_header\n", "") + "0 0 0\n" * 4)
    refused(cli("segment", tmp_path / "x.ply", "-o", tmp_path / "o.ply", timeout=10), 3,
            "end_header")


@needs_cli
def test_ply_huge_element_count(tmp_path):
    (tmp_path / "x.ply").write_text(ply_header(vertices=99999999999999))
    assert (tmp_path / "x.ply").stat().st_size < 200
    refused(cli("segment", tmp_path / "x.ply", "-o", tmp_path / "o.ply", timeout=10), 3,
            "99999999999999", "truncated")


@needs_cli
def test_binary_ply_huge_list(tmp_path):
    body = struct.pack("<12f", *range(12)) + struct.pack("<BI", 255, 0)
    (tmp_path / "x.ply").write_bytes(ply_header("binary_little_endian", faces=1,
                                                face_list="list uchar uint").encode() + body)
    refused(cli("segment", tmp_path / "x.ply", "-o", tmp_path / "o.ply", timeout=10), 3,
            "truncated")


def test_random_labels_many_patches():
    V, F, _ = lanteri.builtin_head(5)
    labels = np.random.default_rng(0).integers(0, 24, len(F))
    with pytest.raises(lanteri.InputError, match="at most 2000"):
        lanteri.Stylizer(V, F, labels)  # refused in well under a second, not 400 s


def test_labels_beyond_the_region_limit():
    V, F, _ = lanteri.builtin_head(6)
    labels = np.arange(len(F)) % 70000  # every face its own patch: 70k regions
    with pytest.raises(lanteri.InputError, match="at most 65000"):
        lanteri.abstract(V, F, labels)


def test_bowtie_vertex_in_a_scan():
    """An open grid (a scan's cut edge all round) with a second patch hung from one of its inner
    vertices: one vertex where faces meet at a single point, inside the region to stylize."""
    V, F = grid(12)
    W, G = grid(4)
    centre = 5 * 12 + 5  # an inner vertex of the first grid
    W = W * 0.2 + V[centre] + [0.2, 0.2, 0.1]  # the second patch's corner 0 goes to `centre`
    G = np.where(G == 0, centre - len(V), G) + len(V)
    V, F = np.r_[V, W], np.r_[F, G].astype(np.int32)
    assert lanteri.check_mesh(V, F)["nonmanifold_vertices"] == 1
    with pytest.raises(lanteri.InputError) as refusal:
        lanteri.Stylizer(V, F, np.zeros(len(F), np.int32))
    message = str(refusal.value)
    assert "not manifold (1 non-manifold vertex)" in message, message
    assert "with only Multiple Faces and Vertices ticked" in message, message


# ---------------------------------------------------------------------------------------------
# Lost files


@needs_cli
def test_full_disk_keeps_the_previous_file(tmp_path):
    out = tmp_path / "out.ply"
    out.write_bytes(b"a good file the user wants to keep")
    p = cli("segment", "builtin:head:4", "-o", out, limit_file_bytes=4096)
    refused(p, 3, "writing", "previous file")
    assert out.read_bytes() == b"a good file the user wants to keep"
    assert [f.name for f in tmp_path.iterdir()] == ["out.ply"], "a temporary file was left behind"


@needs_cli
@pytest.mark.parametrize("flag", ["--labels-out", "--save-params"])
def test_failed_json_write_is_an_error(tmp_path, flag):
    command = "segment" if flag == "--labels-out" else "stylize"
    (tmp_path / "folder").mkdir()
    for target, needle in [(tmp_path / "none" / "x.json", "cannot write"),
                           (tmp_path / "folder", "not a regular file"),
                           ("/dev/full", "not a regular file")]:
        p = cli(command, "builtin:head:4", "-o", tmp_path / "o.ply", flag, target)
        refused(p, 3, needle)
    assert Path("/dev/full").is_char_device()


@needs_cli
def test_output_is_the_input(tmp_path):
    src = tmp_path / "in.obj"
    src.write_text(SQUARE_OBJ)
    refused(cli("segment", src, "--regions", 1, "-o", src), 2, "input file")
    refused(cli("stylize", src, "--regions", 1, "-o", tmp_path / "." / "in.obj"), 2, "input file")
    assert src.read_text() == SQUARE_OBJ
    look = tmp_path / "look.json"
    look.write_text("{}")
    refused(cli("stylize", "builtin:head:4", "--params", look, "-o", tmp_path / "o.ply",
                "--save-params", look), 2, "--params file")
    assert look.read_text() == "{}"


@needs_cli
def test_two_outputs_the_same(tmp_path):
    refused(cli("segment", "builtin:head:4", "-o", tmp_path / "x.ply", "--labels-out",
                tmp_path / "x.ply"), 2, "both name")
    refused(cli("stylize", "builtin:head:4", "-o", tmp_path / "x.obj", "--save-params",
                tmp_path / "x.obj"), 2, "both name")
    assert not (tmp_path / "x.ply").exists()


# ---------------------------------------------------------------------------------------------
# Silent nonsense


def test_region_ids_past_65535():
    V, F = grid(40)
    # Two labels, 0 and 64999, in random patches: splitting them used to number the patches past
    # 65535, where 16-bit ids wrapped and parts meant to stay put moved.
    labels = np.where(np.random.default_rng(1).random(len(F)) < 0.5, 0, 64999)
    for make in (lanteri.abstract, lanteri.Stylizer):
        with pytest.raises(lanteri.InputError, match="at most 65000"):
            make(V, F, labels)


@needs_cli
def test_labels_of_two_to_the_32(tmp_path):
    V, F, _ = lanteri.builtin_head(4)
    (tmp_path / "l.json").write_text(json.dumps({"labels": [2**32] * len(F)}))
    refused(cli("stylize", "builtin:head:4", "--labels", tmp_path / "l.json", "-o",
                tmp_path / "o.ply"), 3, "labels must be whole numbers")
    with pytest.raises(ValueError, match="int32"):
        lanteri.Stylizer(V, F, np.full(len(F), 2**32))


@needs_cli
def test_border_ids_of_two_to_the_32(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps({"borders": [{"regions": [2**32, 1],
                                                              "exaggeration": 2.0}]}))
    refused(cli("stylize", "builtin:head:4", "--params", tmp_path / "p.json", "-o",
                tmp_path / "o.ply"), 3, "borders[0].regions[0]", "4294967296")


@needs_cli
@pytest.mark.parametrize("flag, value", [("--seed", "-1"), ("--regions", "2.7"),
                                         ("--seed", "1e3"), ("--regions", "-4")])
def test_cli_numbers_that_are_not_whole(tmp_path, flag, value):
    refused(cli("segment", "builtin:head:4", flag, value, "-o", tmp_path / "o.ply"), 2, flag)


@pytest.mark.parametrize("scale, needle", [(1e39, "units across"), (1e-300, "units across"),
                                           (1e7, "units across")])
def test_huge_and_tiny_magnitudes(scale, needle):
    V, F, _ = lanteri.builtin_head(4)
    labels = lanteri.segment_vsa(V, F, regions=8)
    with pytest.raises(lanteri.InputError, match=needle):
        lanteri.Stylizer(V * scale, F, labels)


def test_far_offset():
    V, F, _ = lanteri.builtin_head(4)
    labels = lanteri.segment_vsa(V, F, regions=8)
    with pytest.raises(lanteri.InputError, match="origin"):
        lanteri.Stylizer(V + 1e7, F, labels)
    # Within range the result does not depend on where the mesh sits, to float32 precision.
    d = np.linalg.norm(V.max(0) - V.min(0))
    out = []
    for offset in (0.0, 20 * d):
        s = lanteri.Stylizer(V + offset, F, labels)
        s.set_params(exaggeration=0.0)
        out.append(s.update().astype(np.float64) - offset)
    assert np.abs(out[1] - out[0]).max() < 1e-4 * d


def test_obj_parsed_in_float64(tmp_path):
    (tmp_path / "x.obj").write_text("v 10000000.25 0 0\nv 10000001.5 0 0\nv 10000000 1 0\n"
                                    "f 1 2 3\n")
    V, _ = lanteri.load_mesh(tmp_path / "x.obj")
    assert V[0, 0] == 10000000.25 and V[1, 0] == 10000001.5


@needs_cli
@pytest.mark.parametrize("coordinate", ["nan", "-nan", "inf"])
def test_ascii_stl_nan(tmp_path, coordinate):
    (tmp_path / "x.stl").write_text(
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        f"vertex 0 {coordinate} 0\nendloop\nendfacet\nendsolid x\n")
    refused(cli("segment", tmp_path / "x.stl", "--regions", 1, "-o", tmp_path / "o.ply"), 3,
            "NaN or infinite")


@needs_cli
def test_truncated_stl(tmp_path):
    facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n" \
            "endfacet\n"
    text = "solid x\n" + facet * 4 + "endsolid x\n"
    (tmp_path / "a.stl").write_text(text[: len(text) // 2])
    refused(cli("segment", tmp_path / "a.stl", "--regions", 1, "-o", tmp_path / "o.ply"), 3,
            "truncated")
    binary = b"\0" * 80 + struct.pack("<I", 4) + (struct.pack("<12fH", *range(12), 0) * 4)
    (tmp_path / "b.stl").write_bytes(binary[:-70])
    refused(cli("segment", tmp_path / "b.stl", "--regions", 1, "-o", tmp_path / "o.ply"), 3,
            "truncated")


@needs_cli
def test_obj_index_past_the_end(tmp_path):
    (tmp_path / "x.obj").write_text(SQUARE_OBJ + "f 1 3 9\n")
    refused(cli("segment", tmp_path / "x.obj", "--regions", 1, "-o", tmp_path / "o.ply"), 3,
            "line 7", "vertex 9", "4 vertices")


def test_indented_obj(tmp_path):
    (tmp_path / "x.obj").write_text("".join("   " + line + "\r\n" for line in SQUARE_OBJ.splitlines()))
    V, F = lanteri.load_mesh(tmp_path / "x.obj")
    assert V.shape == (4, 3) and F.tolist() == [[0, 1, 2], [0, 2, 3]]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_list_ushort_ushort(tmp_path, fmt):
    header = ply_header(fmt, face_list="list ushort ushort").encode()
    if fmt == "ascii":
        body = b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"
    else:
        e = "<" if fmt.endswith("little_endian") else ">"
        body = struct.pack(e + "12f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0)
        body += struct.pack(e + "4H", 3, 0, 1, 2) + struct.pack(e + "4H", 3, 0, 2, 3)
    (tmp_path / "x.ply").write_bytes(header + body)
    V, F = lanteri.load_mesh(tmp_path / "x.ply")
    assert V.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    assert F.tolist() == [[0, 1, 2], [0, 2, 3]]


@needs_cli
@pytest.mark.parametrize("params", [{"lanteri": "yes"}, {"borders": [{"regions": ["a", 1]}]},
                                    {"regions": [{"region": 0.5}]}, {"borders": 7}])
def test_type_errors_in_json_exit_3(tmp_path, params):
    (tmp_path / "p.json").write_text(json.dumps(params))
    p = cli("stylize", "builtin:head:4", "--params", tmp_path / "p.json", "-o", tmp_path / "o.ply")
    assert p.returncode == 3, p.stderr
    assert "internal" not in p.stderr


@needs_cli
def test_no_stray_print_on_ply(tmp_path):
    V, F, _ = lanteri.builtin_head(4)
    lanteri.save_mesh(tmp_path / "h.ply", V, F)
    p = cli("segment", tmp_path / "h.ply", "-o", tmp_path / "o.ply")
    assert p.returncode == 0 and p.stderr == ""
    assert "invalid faces" not in p.stdout and re.match(r"\d+ vertices", p.stdout)


@needs_cli
def test_coincident_landmarks(tmp_path):
    V, F, lm = lanteri.builtin_head(4)
    points = {k: V[v].tolist() for k, v in lm.items()}
    points["nose_tip"] = points["nose_bridge"]
    (tmp_path / "lm.json").write_text(json.dumps(points))
    p = cli("stylize", "builtin:head:4", "--landmarks", tmp_path / "lm.json", "-o",
            tmp_path / "o.ply")
    refused(p, 3, "same point")
    assert "nan" not in p.stdout.lower()


# ---------------------------------------------------------------------------------------------
# The catalogue lists exactly these cases


def test_catalogue_lists_every_case():
    documented = set(re.findall(r"^\| `([a-z0-9_]+)` \|", CATALOGUE.read_text(), re.M))
    tested = {name[len("test_"):] for name in globals() if name.startswith("test_")}
    tested.discard("catalogue_lists_every_case")
    assert documented == tested, (sorted(documented - tested), sorted(tested - documented))
