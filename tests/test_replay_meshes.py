"""treedyn.replay.load_mesh (trimesh, pycollada for DAE) on every mesh file that the
example-robot-data and pybullet wheels ship (STL, OBJ and DAE; skipped where a wheel is missing).

Each file gives finite vertices, faces that index them, and at least one triangle, or a MeshError
that names the file (pybullet's random_urdfs/168/168.obj holds NaN vertices, and says so)."""

from __future__ import annotations

import os
import sysconfig

import numpy as np
import pytest

from treedyn import replay

FORMATS = (".stl", ".obj", ".dae")


def _roots() -> list[str]:
    out = []
    purelib = sysconfig.get_paths()["purelib"]
    erd = os.path.join(purelib, "cmeel.prefix", "share", "example-robot-data", "robots")
    if os.path.isdir(erd):
        out.append(erd)
    try:
        import pybullet_data

        out.append(pybullet_data.getDataPath())
    except ImportError:
        pass
    return out


def mesh_files() -> list[str]:
    files = []
    for root in _roots():
        for d, _, names in os.walk(root):
            files += [os.path.join(d, n) for n in names if os.path.splitext(n)[1].lower() in FORMATS]
    return sorted(files)


# files whose content is bad (checked by hand): the error must name them
BAD = {"pybullet_data/random_urdfs/168/168.obj": "non-finite vertices"}


def _bad_reason(path: str) -> str | None:
    return next((why for tail, why in BAD.items() if path.replace(os.sep, "/").endswith(tail)), None)


def vertex_sets_match(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether every point of ``a`` has a point of ``b`` within about ``tol`` (cells of side tol:
    a point of b in the same or a neighbouring cell, so at most 2·sqrt(3)·tol away)."""
    lo = np.minimum(a.min(axis=0), b.min(axis=0))
    ka = np.floor((a - lo) / tol).astype(np.int64)
    kb = np.floor((b - lo) / tol).astype(np.int64)
    dims = np.maximum(ka.max(axis=0), kb.max(axis=0)) + 3

    def enc(k):
        return ((k[:, 0] + 1) * dims[1] + (k[:, 1] + 1)) * dims[2] + (k[:, 2] + 1)

    eb = np.unique(enc(kb))
    hit = np.zeros(len(a), dtype=bool)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                hit |= np.isin(enc(ka + [dx, dy, dz]), eb)
    return bool(hit.all())


def test_vertex_set_comparison_can_fail():
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (500, 3))
    b = rng.permutation(a) + rng.uniform(-1e-7, 1e-7, a.shape)  # reordered, within float noise
    assert vertex_sets_match(a, b, 1e-6) and vertex_sets_match(b, a, 1e-6)
    c = b.copy()
    c[17] += [0, 1e-4, 0]  # one vertex moved by 100 tol
    assert not vertex_sets_match(a, c, 1e-6)
    assert not vertex_sets_match(c, a, 1e-6)


def test_every_wheel_mesh_loads():
    files = mesh_files()
    if not files:
        pytest.skip("neither example-robot-data nor pybullet is installed")
    seen = set()
    for path in files:
        why = _bad_reason(path)
        if why is not None:
            with pytest.raises(replay.MeshError, match=why):
                replay.load_mesh(path)
            continue
        m = replay.load_mesh(path)
        seen.add(os.path.splitext(path)[1].lower())
        assert m.n_triangles > 0, path
        assert np.all(np.isfinite(m.vertices)), path
        assert m.faces.min() >= 0 and m.faces.max() < len(m.vertices), path
        if m.colors is not None:
            assert m.colors.shape == (m.n_triangles, 4), path
    assert seen == set(FORMATS), seen


def _area(m) -> float:
    v, f = m.vertices, m.faces
    return float(np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum() / 2)


def _vertex_coloured(path: str) -> bool:
    """A DAE file with ``<input semantic="COLOR">`` vertex colours, which trimesh reads (as
    per-face means) and our parser did not (pybullet's racecar, baxter's gripper, ...)."""
    if not path.lower().endswith(".dae"):
        return False
    with open(path, "rb") as fh:
        return b'semantic="COLOR"' in fh.read()


def test_trimesh_matches_todays_parsers():
    """Before our STL/OBJ/DAE parsers go: trimesh (``replay._load_trimesh``) gives the same vertex
    set as each of them on every wheel mesh, to 1e-6 of the mesh's size (compared as sets, both
    ways: trimesh orders vertices its own way; both are welded as float32 by replay._compact),
    the same number of triangles (to 0.1%), the same area to 1e-6, and the same colours (as sets of RGBA,
    to 0.03: trimesh keeps 8-bit linear colours, clipped to [0, 1], and DAE's are turned to sRGB)."""
    files = mesh_files()
    if not files:
        pytest.skip("neither example-robot-data nor pybullet is installed")
    for path in files:
        if _bad_reason(path) is not None:
            for load in (replay.load_mesh, replay._load_trimesh):
                with pytest.raises(replay.MeshError):
                    load(path)
            continue
        old, new = replay.load_mesh(path), replay._load_trimesh(path)
        diag = float(np.linalg.norm(old.vertices.max(axis=0) - old.vertices.min(axis=0))) or 1.0
        tol = 1e-6 * diag
        assert vertex_sets_match(old.vertices, new.vertices, tol), path
        assert vertex_sets_match(new.vertices, old.vertices, tol), path
        # the same triangles, but for baxter's fingers/limiter.DAE: 22210 from trimesh, 22214 from
        # ours (pycollada drops 4 slivers; the area is the same to 1e-6)
        assert abs(old.n_triangles - new.n_triangles) <= 1e-3 * old.n_triangles, (path, old.n_triangles, new.n_triangles)
        assert _area(new) == pytest.approx(_area(old), rel=1e-6), path
        if old.colors is None:
            assert new.colors is None or _vertex_coloured(path), path
        else:
            assert new.colors is not None, path
            a = np.unique(np.clip(np.nan_to_num(old.colors, nan=-1), -1, 1), axis=0)  # MTL Kd 1.05: trimesh clips
            b = np.unique(np.round(np.nan_to_num(new.colors, nan=-1), 6), axis=0)
            gap = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)  # every colour has a match, both ways
            assert gap.min(axis=1).max() <= 0.03 and gap.min(axis=0).max() <= 0.03, (path, a, b)
