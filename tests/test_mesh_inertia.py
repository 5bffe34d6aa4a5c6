"""Mesh mass properties against MuJoCo (pip `mujoco`): one body holding one mesh geom.

Each case writes a small mesh file (binary STL, ASCII STL, OBJ, MSH) and an MJCF model around it,
compiles it with MuJoCo and compares body_mass, body_ipos, body_iquat and body_inertia with
`treedyn.mesh_inertia` (within 1e-9 relative). The body's inertia frame is the geom's, which
MuJoCo moves to the mesh's centre of mass and principal axes.
"""

import math
import pathlib
import struct

import mujoco  # installed into .venv by `make build`
import numpy as np
import pytest

import treedyn as td

RTOL = 1e-9


def box(a, b, c, origin=(0.0, 0.0, 0.0)):
    """Corners k = x + 2y + 4z of [0,a]x[0,b]x[0,c] + origin, and its quads (outward)."""
    v = [(origin[0] + a * (k & 1), origin[1] + b * ((k >> 1) & 1), origin[2] + c * ((k >> 2) & 1)) for k in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, quads


def triangles(polys):
    return [(p[0], p[j], p[j + 1]) for p in polys for j in range(1, len(p) - 1)]


def rotated(v, R, t):
    return [tuple(R @ np.array(x) + t) for x in v]


def rot(rpy):
    r, p, y = rpy
    cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz],
                     [cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz],
                     [-sy, sx * cy, cx * cy]])


def icosphere(level):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(np.array(x) / np.linalg.norm(x)) for x in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        mid = {}

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = (np.array(v[a]) + np.array(v[b])) / 2
                v.append(tuple(p / np.linalg.norm(p)))
                mid[key] = len(v) - 1
            return mid[key]

        f = [g for a, b, c in f for g in ((a, m(a, b), m(a, c)), (b, m(b, c), m(a, b)), (c, m(a, c), m(b, c)),
                                          (m(a, b), m(b, c), m(a, c)))]
    return v, f


def write_stl(path, v, tris):
    with open(path, "wb") as fh:
        fh.write(b"binary stl written by test_mesh_inertia".ljust(80, b" "))
        fh.write(struct.pack("<I", len(tris)))
        for t in tris:
            fh.write(struct.pack("<3f", 0, 0, 0))
            for i in t:
                fh.write(struct.pack("<3f", *v[i]))
            fh.write(b"\0\0")


def write_ascii_stl(path, v, tris):
    lines = ["solid test"]
    for t in tris:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += ["      vertex %.9g %.9g %.9g" % v[i] for i in t]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid test")
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def write_obj(path, v, polys, groups=None, form=0):
    """OBJ with references of one form (0: i, 1: i/t, 2: i//n, 3: i/t/n), every third face with
    negative (relative) indices, and `o` lines before the faces numbered in `groups`."""
    out = ["# written by test_mesh_inertia"] + ["v %.17g %.17g %.17g" % x for x in v]
    out += [["", "vt 0 0", "vn 0 0 1", "vt 0 0\nvn 0 0 1"][form]]
    for k, p in enumerate(polys):
        if groups and k in groups:
            out.append("o " + groups[k])
        refs = []
        for i in p:
            j = i + 1 if k % 3 else i - len(v)
            refs.append([f"{j}", f"{j}/1", f"{j}//1", f"{j}/1/1"][form])
        out.append("f " + " ".join(refs))
    pathlib.Path(path).write_text("\n".join(out) + "\n")


def write_msh(path, v, tris):
    with open(path, "wb") as fh:
        fh.write(struct.pack("<4i", len(v), 0, 0, len(tris)))
        for x in v:
            fh.write(struct.pack("<3f", *x))
        for t in tris:
            fh.write(struct.pack("<3i", *t))


def mujoco_body(tmp_path, mesh_file, scale, density, inertia, name):
    xml = f"""<mujoco model="{name}">
  <asset><mesh name="m" file="{mesh_file}" scale="{' '.join(map(repr, scale))}" inertia="{inertia}"/></asset>
  <worldbody><body name="b"><freejoint/><geom type="mesh" mesh="m" density="{density!r}"/></body></worldbody>
</mujoco>"""
    path = tmp_path / f"{name}.xml"
    path.write_text(xml)
    m = mujoco.MjModel.from_xml_path(str(path))
    return m.body_mass[1], m.body_ipos[1].copy(), m.body_iquat[1].copy(), m.body_inertia[1].copy()


def quat_to_mat(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def compare(tmp_path, mesh_file, scale=(1.0, 1.0, 1.0), density=1000.0, inertia="legacy"):
    """treedyn against MuJoCo for one mesh geom: mass, centre of mass, principal moments, the
    inertia tensor, and each principal axis whose moment is apart from the others (by 1e-4)."""
    name = pathlib.Path(mesh_file).stem
    mass, ipos, iquat, moments = mujoco_body(tmp_path, mesh_file, scale, density, inertia, name)
    t_mass, t_com, t_rot, t_moments = td.mesh_inertia(str(tmp_path / mesh_file), scale, density, inertia)
    size = np.max(np.abs(ipos)) + np.max(moments / mass) ** 0.5
    assert t_mass == pytest.approx(mass, rel=RTOL)
    np.testing.assert_allclose(t_com, ipos, rtol=0, atol=RTOL * size)
    np.testing.assert_allclose(t_moments, moments, rtol=RTOL, atol=RTOL * np.max(moments))
    # the inertia tensor about the centre of mass, in mesh coordinates
    R = quat_to_mat(iquat)
    np.testing.assert_allclose(t_rot @ np.diag(t_moments) @ t_rot.T, R @ np.diag(moments) @ R.T,
                               rtol=0, atol=RTOL * np.max(moments))
    axes = 0
    for k in range(3):
        if min(abs(moments[k] - moments[j]) for j in range(3) if j != k) > 1e-4 * np.max(moments):
            np.testing.assert_allclose(t_rot[:, k], R[:, k], rtol=0, atol=1e-9)
            axes += 1
    return mass, ipos, moments, axes


@pytest.fixture
def d(tmp_path):
    return tmp_path


def test_box_binary_stl_scaled(d):
    v, q = box(1.0, 2.0, 3.0)
    write_stl(d / "box.stl", v, triangles(q))
    mass, _, moments, _ = compare(d, "box.stl", scale=(0.1, 0.2, 0.3), density=700.0)
    a, b, c = 0.1, 0.4, 0.9
    assert mass == pytest.approx(700.0 * a * b * c, rel=1e-6)  # float32 vertices
    assert sorted(moments) == pytest.approx(sorted([mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12,
                                                    mass * (a * a + b * b) / 12]), rel=1e-6)


def test_off_centre_rotated_box_obj_exact_and_legacy(d):
    v, q = box(0.3, 0.5, 0.9)
    v = rotated(v, rot((0.4, -0.9, 2.1)), np.array([0.7, -1.2, 0.4]))
    write_obj(d / "rbox.obj", v, q, form=3)
    for mode in ["legacy", "exact", "convex"]:
        compare(d, "rbox.obj", inertia=mode)


def test_ascii_stl_agrees_with_mujoco_through_binary(d):
    # MuJoCo reads binary STL only: the ASCII file of the same mesh must give its binary's results
    v, f = icosphere(2)
    v = [(0.2 * x, 0.3 * y, 0.5 * z) for x, y, z in v]
    write_stl(d / "ell.stl", v, f)
    write_ascii_stl(d / "ell_ascii.stl", v, f)
    compare(d, "ell.stl", inertia="exact")
    binary = td.mesh_inertia(str(d / "ell.stl"), None, 1000.0, "exact")
    ascii_ = td.mesh_inertia(str(d / "ell_ascii.stl"), None, 1000.0, "exact")
    assert binary[0] == ascii_[0]
    for x, y in zip(binary[1:], ascii_[1:]):
        np.testing.assert_array_equal(x, y)


def test_sphere_shell_and_solid(d):
    v, f = icosphere(3)
    write_stl(d / "sphere.stl", v, f)
    for mode in ["shell", "legacy", "exact"]:
        # a sphere's moments are equal up to the discretisation: its axes are not compared
        compare(d, "sphere.stl", scale=(0.25, 0.25, 0.25), inertia=mode, density=50.0)


def test_non_convex_l_shape(d):
    # an L-shaped prism: legacy overcounts, exact is the true volume, convex the hull's
    pts2 = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 3), (0, 3)]
    v = [(x, y, z) for z in (0.0, 0.5) for x, y in pts2]
    sides = [(k, (k + 1) % 6, (k + 1) % 6 + 6, k + 6) for k in range(6)]
    # the concave polygons as triangles from a convex corner (the L's caps are not fans from 0)
    caps = [(0, 3, 4), (0, 4, 5), (0, 1, 2), (0, 2, 3)]
    tris = [(c, b, a) for a, b, c in caps] + [(a + 6, b + 6, c + 6) for a, b, c in caps] + triangles(sides)
    write_obj(d / "lshape.obj", v, tris, form=1)
    results = {mode: compare(d, "lshape.obj", inertia=mode) for mode in ["legacy", "exact", "convex"]}
    assert results["exact"][0] == pytest.approx(1000.0 * 4 * 0.5, rel=1e-12)
    assert results["convex"][0] > results["exact"][0]


def test_tetrahedron_msh_and_negative_scale(d):
    v = [(0.0, 0.0, 0.0), (1.0, 0.1, 0.0), (0.2, 0.8, 0.1), (0.3, 0.2, 0.9)]
    f = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
    write_msh(d / "tet.msh", v, f)
    compare(d, "tet.msh", scale=(0.5, 0.7, 1.3))
    for mode in ["legacy", "exact", "convex", "shell"]:
        compare(d, "tet.msh", scale=(-1.0, 1.0, 1.0), inertia=mode)
    write_stl(d / "tet.stl", v, f)
    # a mirror: MuJoCo reverses the faces' winding
    for mode in ["legacy", "exact"]:
        compare(d, "tet.stl", scale=(-0.5, 0.7, 1.3), inertia=mode)


def test_pentagon_prism_polygons(d):
    v = [(math.cos(2 * math.pi * k / 5), math.sin(2 * math.pi * k / 5), z) for z in (0.0, 1.0) for k in range(5)]
    polys = [tuple(range(4, -1, -1)), tuple(range(5, 10))] + [(k, (k + 1) % 5, (k + 1) % 5 + 5, k + 5) for k in range(5)]
    write_obj(d / "pent.obj", v, polys, form=2)
    # two equal principal moments: only the third axis is defined (and compared)
    compare(d, "pent.obj")


def test_small_mesh_keeps_mujoco_jacobi_tolerance(d):
    # a 1 cm rotated box: its inertia per unit density is ~1e-10, near MuJoCo's absolute 1e-12
    # stopping tolerance of the Jacobi iteration, which treedyn follows
    v, q = box(0.004, 0.01, 0.02)
    v = rotated(v, rot((0.3, 0.2, -0.5)), np.array([0.01, 0.0, 0.0]))
    write_stl(d / "small.stl", v, triangles(q))
    compare(d, "small.stl")


def test_random_boxes_and_tetrahedra(d):
    # seeded sweep over sizes from 1 cm to 3 m: the principal axes follow MuJoCo's Jacobi iteration
    rng = np.random.default_rng(11)
    for case in range(24):
        size = 10 ** rng.uniform(-2, 0.5)
        if case % 2 == 0:
            v, q = box(*(rng.uniform(0.1, 1.0, 3) * size))
            f = triangles(q)
        else:
            v = [tuple(x) for x in rng.normal(size=(4, 3)) * size]
            a, b, c, e = (np.array(x) for x in v)
            inward = np.dot(b - a, np.cross(c - a, e - a)) < 0
            f = [(0, 1, 2), (0, 3, 1), (1, 3, 2), (0, 2, 3)] if inward else [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
        v = rotated(v, rot(rng.uniform(-3, 3, 3)), rng.normal(size=3) * size)
        write_stl(d / f"rand{case}.stl", v, f)
        compare(d, f"rand{case}.stl", inertia=["legacy", "exact"][case % 2])


def test_vertex_only_obj_uses_the_convex_hull(d):
    rng = np.random.default_rng(3)
    v = [tuple(x) for x in rng.normal(size=(40, 3)) * [0.3, 0.2, 0.1]]
    write_obj(d / "cloud.obj", v, [])
    compare(d, "cloud.obj")
    compare(d, "cloud.obj", inertia="convex")


def test_obj_keeps_only_the_first_object(d):
    v, q = box(1.0, 1.0, 1.0)
    write_obj(d / "twoobj.obj", v, q, groups={0: "first", 3: "second"})
    mass = compare(d, "twoobj.obj")[0]
    assert mass < 1000.0  # half a cube's faces: MuJoCo ignores the second object


def test_open_mesh_shell_and_solid(d):
    # an open box (no lid) has no volume; as a shell its area carries the mass
    v, q = box(1.0, 2.0, 0.5)
    write_stl(d / "tray.stl", v, triangles(q[:1] + q[2:]))
    compare(d, "tray.stl", inertia="shell", density=3.0)
    # as a solid its "volume" depends on the tetrahedra's apex: MuJoCo's number all the same
    compare(d, "tray.stl", inertia="legacy")
    compare(d, "tray.stl", inertia="exact")


def test_errors_name_the_file(d):
    (d / "bad.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 3) + b"\0" * 20)
    with pytest.raises(td.ModelError, match=r"bad\.stl: truncated binary STL"):
        td.mesh_inertia(str(d / "bad.stl"))
    with pytest.raises(ValueError, match="unknown mesh inertia mode"):
        td.mesh_inertia(str(d / "bad.stl"), None, 1000.0, "solid")
    with pytest.raises(ValueError, match="scale"):
        td.mesh_inertia(str(d / "bad.stl"), [1.0, 2.0])


DOG = None
try:
    import dm_control  # noqa: F401

    DOG = pathlib.Path(dm_control.__file__).parent / "suite" / "dog_assets"
except ImportError:
    pass


@pytest.mark.skipif(DOG is None, reason="dm_control (pip install --no-deps dm_control) not installed")
def test_dm_control_dog_meshes(d):
    # dm_control's dog: 177 bone meshes (binary STL), legacy inertia, density 1100 as in dog.xml
    meshes = sorted(DOG.glob("*.stl"))
    assert len(meshes) > 100
    axes = 0
    for path in meshes:
        (d / path.name).symlink_to(path)
        axes += compare(d, path.name, density=1100.0)[3]
    assert axes > 2 * len(meshes)
