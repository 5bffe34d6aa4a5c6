"""treedyn.replay.load_mesh (trimesh, pycollada for DAE) on every mesh file that the
example-robot-data and pybullet wheels ship (STL, OBJ and DAE; skipped where a wheel is missing).

Each file gives finite vertices, faces that index them, and at least one triangle, or a MeshError
that names the file (pybullet's random_urdfs/168/168.obj holds NaN vertices, and says so). Before
our own STL/OBJ/DAE parsers were removed, a test here compared trimesh's vertex sets, triangle
counts, areas and colours with theirs on all 1992 of these files (see the commit that added
replay._load_trimesh)."""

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

