"""treedyn.replay: URDF visuals, mesh loaders, package:// resolution, decimation, the HTML writer,
and the page itself in headless Chromium (skipped without chromium, chromedriver and selenium).

The mesh fixtures (a cube in every format) are written by the tests into tmp_path."""

from __future__ import annotations

import base64
import json
import math
import os
import re
import shutil
import struct
import tempfile
import time
import zlib

import numpy as np
import pytest

import treedyn as td
from treedyn import replay
from treedyn.replay import Mesh, MeshError, decimate, load_mesh, parse_visuals, resolve_mesh_path, write_html

# --------------------------------------------------------------------------- helpers


class Traj:
    def __init__(self, t, q):
        self.t = np.asarray(t, dtype=float)
        self.q = np.asarray(q, dtype=float)


def sine_traj(model, duration=5.0, rate=200.0, amp=0.8):
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    q = np.tile(model.neutral(), (len(t), 1))
    for k in range(model.nv):
        q[:, k] += amp * np.sin(2 * np.pi * 0.3 * t + 0.7 * k)
    return Traj(t, q)


def page_data(path) -> dict:
    text = open(path, encoding="utf-8").read()
    m = re.search(r'<script type="application/json" id="treedyn-data">(.*?)</script>', text, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1))


def n_triangles(data) -> int:
    total = 0
    for p in data["parts"]:
        if p["kind"] != "mesh":
            continue
        g = data["geoms"][p["geom"]]
        total += len(base64.b64decode(g["i"])) // (4 if g["u32"] else 2) // 3
    return total


# the unit cube [0, 1]^3: 8 corners, 6 quads wound counter-clockwise seen from outside
CUBE_V = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]  # index 4x + 2y + z
CUBE_QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
CUBE_TRIS = [t for a, b, c, d in CUBE_QUADS for t in ((a, b, c), (a, c, d))]


def write_stl_binary(path, scale=1.0):
    with open(path, "wb") as fh:
        fh.write(b"solid but binary".ljust(80, b" "))  # a binary header that says "solid"
        fh.write(struct.pack("<I", len(CUBE_TRIS)))
        for tri in CUBE_TRIS:
            fh.write(struct.pack("<3f", 0, 0, 0))
            for i in tri:
                fh.write(struct.pack("<3f", *(scale * c for c in CUBE_V[i])))
            fh.write(b"\0\0")


def write_stl_ascii(path):
    lines = ["solid cube"]
    for tri in CUBE_TRIS:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += [f"      vertex {x:e} {y:e} {z:e}" for x, y, z in (CUBE_V[i] for i in tri)]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid cube")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def write_obj(path):
    folder = os.path.dirname(path)
    with open(os.path.join(folder, "cube.mtl"), "w") as fh:
        fh.write("newmtl red\nKd 1 0 0\nd 1\nnewmtl blue\nKd 0 0 1\n")
    out = ["# cube", "mtllib cube.mtl", "o cube"]
    out += [f"v {x} {y} {z}" for x, y, z in CUBE_V]
    out += ["vt 0 0", "vn 0 0 1"]
    out.append("usemtl red")
    for k, (a, b, c, d) in enumerate(CUBE_QUADS):
        if k == 3:
            out.append("usemtl blue")
        if k % 3 == 0:  # v/vt/vn
            out.append(f"f {a + 1}/1/1 {b + 1}/1/1 {c + 1}/1/1 {d + 1}/1/1")
        elif k % 3 == 1:  # v//vn, negative (relative) indices
            out.append("f " + " ".join(f"{i - 8}//1" for i in (a, b, c, d)))
        else:  # v/vt
            out.append("f " + " ".join(f"{i + 1}/1" for i in (a, b, c, d)))
    with open(path, "w") as fh:
        fh.write("\n".join(out) + "\n")


def write_dae(path, *, up="Z_UP", meter="1", node_xf="", prim="triangles"):
    pos = " ".join(f"{c}" for v in CUBE_V for c in v)
    nrm = "0 0 1 0 0 -1"
    if prim == "triangles":
        p = " ".join(f"{i} {k % 2}" for tri in CUBE_TRIS for k, i in enumerate(tri))
        body = f'<triangles material="mat" count="12"><input semantic="VERTEX" source="#cube-v" offset="0"/>' \
               f'<input semantic="NORMAL" source="#cube-n" offset="1"/><p>{p}</p></triangles>'
    elif prim == "polylist":
        p = " ".join(f"{i} 0" for q in CUBE_QUADS for i in q)
        body = f'<polylist material="mat" count="6"><input semantic="VERTEX" source="#cube-v" offset="0"/>' \
               f'<input semantic="NORMAL" source="#cube-n" offset="1"/><vcount>{" ".join(["4"] * 6)}</vcount>' \
               f'<p>{p}</p></polylist>'
    else:  # polygons: one <p> per polygon
        ps = "".join("<p>" + " ".join(f"{i} 0" for i in q) + "</p>" for q in CUBE_QUADS)
        body = f'<polygons material="mat" count="6"><input semantic="VERTEX" source="#cube-v" offset="0"/>' \
               f'<input semantic="NORMAL" source="#cube-n" offset="1"/>{ps}</polygons>'
    text = f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter="{meter}"/><up_axis>{up}</up_axis></asset>
  <library_effects><effect id="fx"><profile_COMMON><technique sid="common"><lambert>
    <diffuse><color>0.2140 0.2140 0.2140 1</color></diffuse></lambert></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="mat-id"><instance_effect url="#fx"/></material></library_materials>
  <library_geometries><geometry id="cube"><mesh>
    <source id="cube-p"><float_array id="cube-p-a" count="24">{pos}</float_array>
      <technique_common><accessor source="#cube-p-a" count="8" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <source id="cube-n"><float_array id="cube-n-a" count="6">{nrm}</float_array>
      <technique_common><accessor source="#cube-n-a" count="2" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="cube-v"><input semantic="POSITION" source="#cube-p"/></vertices>
    {body}
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene">
    <node id="n1">{node_xf}
      <instance_geometry url="#cube"><bind_material><technique_common>
        <instance_material symbol="mat" target="#mat-id"/></technique_common></bind_material></instance_geometry>
    </node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"""
    with open(path, "w") as fh:
        fh.write(text)


def one_link_urdf(geometry: str, extra_links: str = "") -> str:
    return f"""<robot name="fixture">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry>{geometry}</geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  <link name="arm"><inertial><origin xyz="0 0 0.25"/><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.05 0.05 0.5"/></geometry></visual></link>
  {extra_links}
</robot>
"""


# --------------------------------------------------------------------------- URDF visuals

VISUALS_URDF = """<robot name="v">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="a">
    <visual><origin xyz="1 2 3" rpy="0.1 0.2 0.3"/><geometry><box size="0.1 0.2 0.3"/></geometry>
      <material name="blue"/></visual>
    <visual><geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="inline"><color rgba="0.5 0.25 0 0.8"/></material></visual>
  </link>
  <link name="b">
    <visual><geometry><sphere radius="0.07"/></geometry><material name="inline"/></visual>
    <visual><origin rpy="0 0 1.5707963267948966"/>
      <geometry><mesh filename="package://pkg/meshes/m.stl" scale="0.001 0.002 0.003"/></geometry></visual>
    <collision><geometry><box size="9 9 9"/></geometry></collision>
  </link>
  <link name="c"/>
</robot>"""


def test_parse_visuals_geometry_and_materials():
    vis = parse_visuals(VISUALS_URDF)
    assert sorted(vis) == ["a", "b"]
    box, cyl = vis["a"]
    assert box.kind == "box" and box.size == (0.1, 0.2, 0.3)
    assert box.rgba == (0.0, 0.0, 1.0, 1.0)  # named robot-level material
    np.testing.assert_allclose(box.origin[:3, 3], [1, 2, 3])
    assert cyl.kind == "cylinder" and cyl.radius == 0.05 and cyl.length == 0.4
    assert cyl.rgba == (0.5, 0.25, 0.0, 0.8)  # inline colour
    sph, mesh = vis["b"]
    assert sph.kind == "sphere" and sph.radius == 0.07
    assert sph.rgba == (0.5, 0.25, 0.0, 0.8)  # a name defined inside another visual
    assert mesh.kind == "mesh" and mesh.filename == "package://pkg/meshes/m.stl"
    assert mesh.scale == (0.001, 0.002, 0.003) and mesh.rgba is None  # no material: default grey
    np.testing.assert_allclose(mesh.origin[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_rpy_is_fixed_axis_xyz():
    r, p, y = 0.1, 0.2, 0.3

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    np.testing.assert_allclose(replay.rpy_matrix(r, p, y), rot(2, y) @ rot(1, p) @ rot(0, r), atol=1e-15)
    vis = parse_visuals(VISUALS_URDF)
    np.testing.assert_allclose(vis["a"][0].origin[:3, :3], rot(2, y) @ rot(1, p) @ rot(0, r), atol=1e-15)


def test_bad_visual_is_a_warning():
    w: list[str] = []
    vis = parse_visuals('<robot name="x"><link name="l"><visual><geometry><cone/></geometry></visual>'
                        '<visual><geometry><box size="1 2"/></geometry></visual></link></robot>', w)
    assert vis == {} and len(w) == 2 and all("'l'" in x for x in w)


# --------------------------------------------------------------------------- mesh files


def check_cube(mesh: Mesh, lo=(0, 0, 0), hi=(1, 1, 1)):
    assert mesh.n_triangles == 12
    assert len(mesh.vertices) == 8
    np.testing.assert_allclose(mesh.bounds()[0], lo, atol=1e-6)
    np.testing.assert_allclose(mesh.bounds()[1], hi, atol=1e-6)
    assert replay._closed_and_oriented(mesh.faces)


def test_stl_binary_and_ascii(tmp_path):
    write_stl_binary(tmp_path / "b.stl")
    write_stl_ascii(tmp_path / "a.STL")
    check_cube(load_mesh(str(tmp_path / "b.stl")))
    check_cube(load_mesh(str(tmp_path / "a.STL")))
    m = load_mesh(str(tmp_path / "b.stl"))
    assert replay._signed_volume(m.vertices, m.faces) == pytest.approx(1.0)


def test_obj_polygons_negative_indices_and_colours(tmp_path):
    write_obj(str(tmp_path / "cube.obj"))
    m = load_mesh(str(tmp_path / "cube.obj"))
    check_cube(m)
    assert replay._signed_volume(m.vertices, m.faces) == pytest.approx(1.0)
    colours = {tuple(c) for c in m.colors}
    assert colours == {(1.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0)}
    assert sum(1 for c in m.colors if c[2] == 1.0) == 6  # three blue quads


@pytest.mark.parametrize("prim", ["triangles", "polylist", "polygons"])
def test_dae_primitives(tmp_path, prim):
    write_dae(str(tmp_path / "c.dae"), prim=prim)
    m = load_mesh(str(tmp_path / "c.dae"))
    check_cube(m)
    assert replay._signed_volume(m.vertices, m.faces) == pytest.approx(1.0)
    # diffuse 0.214 (linear) is shown as sRGB 0.5
    np.testing.assert_allclose(m.colors[0], [0.5, 0.5, 0.5, 1.0], atol=2e-3)


def test_dae_units_up_axis_and_node_transforms(tmp_path):
    # centimetres, Y up, node: translate then scale (applied to the geometry in reverse order)
    write_dae(str(tmp_path / "c.dae"), meter="0.01", up="Y_UP",
              node_xf="<translate>100 0 0</translate><scale>2 1 1</scale>")
    m = load_mesh(str(tmp_path / "c.dae"))
    # in the file: x in [100, 102], y, z in [0, 1] (cm); Y_UP is not turned (as in Pinocchio, rviz)
    check_cube(m, lo=(1.0, 0.0, 0.0), hi=(1.02, 0.01, 0.01))
    # a 4x4 <matrix> (row-major) and <rotate> (degrees)
    write_dae(str(tmp_path / "d.dae"),
              node_xf="<matrix>1 0 0 0 0 1 0 0 0 0 1 5 0 0 0 1</matrix><rotate>0 0 1 90</rotate>")
    check_cube(load_mesh(str(tmp_path / "d.dae")), lo=(-1, 0, 5), hi=(0, 1, 6))


def test_bad_mesh_files(tmp_path):
    (tmp_path / "x.ply").write_text("ply\n")
    (tmp_path / "x.dae").write_text("<COLLADA><not closed")
    (tmp_path / "x.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 1000))  # truncated binary STL
    (tmp_path / "y.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    for name in ("x.ply", "x.dae", "x.stl", "y.obj", "missing.stl"):
        with pytest.raises(MeshError):
            load_mesh(str(tmp_path / name))


# --------------------------------------------------------------------------- file names


def test_package_resolution(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    # a ROS-like tree: ws/src/my_robot/{urdf,meshes} and prefix/share/other_pkg/meshes
    urdf_dir = tmp_path / "ws" / "src" / "my_robot" / "urdf"
    urdf_dir.mkdir(parents=True)
    (tmp_path / "ws" / "src" / "my_robot" / "meshes").mkdir()
    write_stl_binary(tmp_path / "ws" / "src" / "my_robot" / "meshes" / "m.stl")
    share = tmp_path / "ws" / "share" / "other_pkg" / "meshes"
    share.mkdir(parents=True)
    write_stl_binary(share / "o.stl")
    elsewhere = tmp_path / "elsewhere" / "my_robot" / "meshes"
    elsewhere.mkdir(parents=True)
    write_stl_binary(elsewhere / "m.stl")
    d = str(urdf_dir)

    mine = str(tmp_path / "ws" / "src" / "my_robot" / "meshes" / "m.stl")
    # upward search: an ancestor named like the package, and <dir>/share/PKG
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", d) == mine
    assert resolve_mesh_path("package://other_pkg/meshes/o.stl", d) == str(share / "o.stl")
    # package_dirs first: a mapping, and a list of folders that hold packages
    other = str(elsewhere / "m.stl")
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", d,
                             {"my_robot": str(tmp_path / "elsewhere" / "my_robot")}) == other
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", d, [str(tmp_path / "elsewhere")]) == other
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", None, [str(tmp_path / "elsewhere")]) == other
    # a mapping that lacks the file falls back to the search
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", d, {"my_robot": str(tmp_path)}) == mine
    # ROS_PACKAGE_PATH
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "elsewhere"))
    assert resolve_mesh_path("package://my_robot/meshes/m.stl", None) == other
    # relative, absolute, file://
    assert resolve_mesh_path("../meshes/m.stl", d) == mine
    assert resolve_mesh_path(mine, None) == mine
    assert resolve_mesh_path("file://" + mine, "/nonexistent") == mine
    assert resolve_mesh_path("package://nope/m.stl", d) is None
    assert resolve_mesh_path("../meshes/none.stl", d) is None


def test_write_html_with_meshes_package_dirs_and_missing_mesh(tmp_path):
    pkg = tmp_path / "pkgs" / "fixture_pkg" / "meshes"
    pkg.mkdir(parents=True)
    write_stl_binary(pkg / "cube.stl")
    write_obj(str(pkg / "cube.obj"))
    write_dae(str(pkg / "cube.dae"))
    robot = tmp_path / "robot"
    robot.mkdir()
    extra = """
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0 0 0.5"/></joint>
  <link name="tip"><visual><geometry><mesh filename="package://fixture_pkg/meshes/cube.obj"/></geometry></visual>
    <visual><geometry><mesh filename="package://fixture_pkg/meshes/cube.dae" scale="0.1 0.1 0.1"/></geometry></visual></link>
  <joint name="j3" type="fixed"><parent link="arm"/><child link="ghost"/><origin xyz="0.2 0 0.5"/></joint>
  <link name="ghost"><visual><geometry><mesh filename="package://fixture_pkg/meshes/nothere.stl"/></geometry></visual></link>
"""
    urdf = robot / "r.urdf"
    urdf.write_text(one_link_urdf('<mesh filename="package://fixture_pkg/meshes/cube.stl" scale="0.1 0.1 0.1"/>', extra))
    model = td.Model.from_urdf(str(urdf))
    traj = sine_traj(model, 1.0, 100.0)
    out = tmp_path / "r.html"
    warnings = write_html(model, traj, str(out), package_dirs=[str(tmp_path / "pkgs")])
    assert len(warnings) == 1
    assert "'ghost'" in warnings[0] and "nothere.stl" in warnings[0]
    data = page_data(out)
    links = {link["name"]: link for link in data["links"]}
    assert links["ghost"]["fallback"] and not links["base"]["fallback"] and not links["tip"]["fallback"]
    names = data["stick"]["names"]
    assert [names[i] for i in data["stick"]["fallback"]] == ["ghost"]
    # STL cube + arm box + OBJ cube (two colours: two parts) + DAE cube
    assert len(data["parts"]) == 5
    edges = {(names[a], names[b]) for a, b in data["stick"]["edges"]}
    assert edges == {("base", "arm"), ("arm", "tip"), ("arm", "ghost")}
    assert len(data["times"]) == 61

    # without package_dirs the meshes cannot be found: a warning for each, links fall back
    warnings = write_html(model, traj, str(out))
    assert len(warnings) == 4 and all("not found" in w for w in warnings)
    data = page_data(out)
    assert len(data["parts"]) == 1  # the arm box only
    assert sorted(data["stick"]["fallback"]) == sorted(names.index(n) for n in ("base", "tip", "ghost"))

    # a mapping, and a broken file: "could not be read"
    (pkg / "nothere.stl").write_bytes(b"garbage")
    warnings = write_html(model, traj, str(out), package_dirs={"fixture_pkg": str(tmp_path / "pkgs" / "fixture_pkg")})
    assert len(warnings) == 1 and "'ghost'" in warnings[0] and "could not be read" in warnings[0]


# --------------------------------------------------------------------------- decimation


def fine_sphere(n_lat=120, n_lon=240) -> Mesh:
    th = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    v = [[0, 0, -1]] + [[np.cos(a) * np.cos(b), np.cos(a) * np.sin(b), np.sin(a)] for a in th for b in ph] + [[0, 0, 1]]
    f = []
    top = len(v) - 1
    r = lambda i, j: 1 + i * n_lon + j % n_lon  # noqa: E731
    for j in range(n_lon):
        f.append((0, r(0, j + 1), r(0, j)))
        f.append((top, r(n_lat - 2, j), r(n_lat - 2, j + 1)))
    for i in range(n_lat - 2):
        for j in range(n_lon):
            f += [(r(i, j), r(i, j + 1), r(i + 1, j + 1)), (r(i, j), r(i + 1, j + 1), r(i + 1, j))]
    return Mesh(np.array(v, dtype=float), np.array(f))


def test_decimate_caps_triangles_and_keeps_shape():
    m = fine_sphere()
    assert m.n_triangles > 50000
    d = decimate(m, 2000)
    assert 300 < d.n_triangles <= 2000
    np.testing.assert_allclose(d.bounds()[0], [-1, -1, -1], atol=0.1)
    np.testing.assert_allclose(d.bounds()[1], [1, 1, 1], atol=0.1)
    assert np.all(np.abs(np.linalg.norm(d.vertices, axis=1) - 1) < 0.1)
    assert decimate(d, 10**6) is d


def test_write_html_caps_total_triangles(tmp_path):
    m = fine_sphere(80, 160)  # ~25k triangles, written as a binary STL used twice
    with open(tmp_path / "s.stl", "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", m.n_triangles))
        for tri in m.faces:
            fh.write(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *m.vertices[i]) for i in tri) + b"\0\0")
    extra = """<joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0 0 0.5"/></joint>
  <link name="tip"><visual><geometry><mesh filename="s.stl" scale="0.1 0.1 0.1"/></geometry></visual></link>"""
    (tmp_path / "r.urdf").write_text(one_link_urdf('<mesh filename="s.stl" scale="0.2 0.2 0.2"/>', extra))
    model = td.Model.from_urdf(str(tmp_path / "r.urdf"))
    warnings = write_html(model, sine_traj(model, 0.5, 50), str(tmp_path / "r.html"), max_triangles=5000)
    assert len(warnings) == 1 and "decimated" in warnings[0]
    data = page_data(tmp_path / "r.html")
    assert 2500 < n_triangles(data) <= 5000


# --------------------------------------------------------------------------- the page


def test_write_html_arm7(tmp_path):
    model = td.load("arm7")
    traj = sine_traj(model, 5.0, 200.0)  # 1001 samples
    out = tmp_path / "arm7.html"
    warnings = write_html(model, traj, str(out), title="arm <7>")
    assert warnings == []
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "<title>arm &lt;7&gt;</title>" in text
    # self-contained: no external scripts, styles, images or fetches
    assert not re.search(r"""<(script|link|img|iframe)[^>]+(src|href)\s*=\s*["']?(https?:)?//""", text, re.I)
    assert not re.search(r"<script[^>]+src=", text, re.I)
    assert "fetch(" not in text and "XMLHttpRequest" not in text and "import(" not in text
    assert 'id="time"' in text and 'type="range"' in text and 'id="play"' in text and "<canvas" in text
    assert text.count("<script") == 3  # the data, three.js and the viewer, all inline
    assert "three.js r187" in text
    data = page_data(out)
    assert len(data["times"]) == 301  # 5 s at 60 samples/s, both ends
    assert data["times"][0] == 0.0 and data["times"][-1] == pytest.approx(5.0)
    per_second = np.bincount(np.floor(np.array(data["times"][:-1]) + 1e-9).astype(int))
    assert np.all(np.diff(data["times"]) > 0) and per_second.max() <= 60
    n_links = len(data["links"])
    assert n_links == 10  # every arm7 link, flange and tool included, has visuals
    poses = np.frombuffer(base64.b64decode(data["poses"]), dtype="<f4")
    assert poses.size == 301 * n_links * 12
    points = np.frombuffer(base64.b64decode(data["stick"]["points"]), dtype="<f4")
    assert points.size == 301 * len(model.frame_names) * 3
    # the embedded placements are the model's frame placements at those samples
    k = 150
    i = int(np.argmin(np.abs(traj.t - data["times"][k])))
    expect = model.frame_placements(traj.q[i])
    got = poses.reshape(301, n_links, 12)[k]
    names = [link["name"] for link in data["links"]]
    for j, name in enumerate(names):
        e = expect[model.frame_names.index(name)]
        np.testing.assert_allclose(got[j, :9].reshape(3, 3), e[:3, :3], atol=1e-6)
        np.testing.assert_allclose(got[j, 9:], e[:3, 3], atol=1e-6)
    colours = {tuple(p["rgba"]) for p in data["parts"]}
    assert (0.15, 0.35, 0.75, 1.0) in colours  # arm7's named "blue"
    lo, hi = np.array(data["bbox"][:3]), np.array(data["bbox"][3:])
    assert np.all(hi - lo > 0.1) and hi[2] > 0.5

    # sampling: max_fps, and slower trajectories kept whole
    write_html(model, traj, str(out), max_fps=10)
    assert len(page_data(out)["times"]) == 51
    slow = sine_traj(model, 2.0, 25.0)
    write_html(model, slow, str(out))
    assert len(page_data(out)["times"]) == 51


def test_write_html_stick_only_and_bad_input(tmp_path):
    xml = """<robot name="sticks"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/>
      <origin xyz="0 0 1"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="k" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0 0 1"/></joint><link name="c"/></robot>"""
    model = td.Model.from_urdf(xml)
    out = tmp_path / "s.html"
    assert write_html(model, Traj([0.0, 1.0], [[0.0], [1.0]]), str(out)) == []
    data = page_data(out)
    assert data["parts"] == [] and data["links"] == []
    assert len(data["stick"]["edges"]) == 2
    assert write_html(model, Traj([0.0], [[0.3]]), str(out)) == []  # a single sample
    with pytest.raises(ValueError):
        write_html(model, Traj([0.0, 1.0], [[0.0, 1.0], [1.0, 2.0]]), str(out))
    with pytest.raises(ValueError):
        write_html(model, Traj([1.0, 0.0], [[0.0], [1.0]]), str(out))
    with pytest.raises(ValueError):
        write_html(model, Traj([], np.zeros((0, 1))), str(out))


# --------------------------------------------------------------------------- headless Chromium

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def decode_png(data: bytes) -> tuple[int, int, int, bytes]:
    """(width, height, channels, raw pixels) of an 8-bit RGB or RGBA, non-interlaced PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos: pos + 4])
        kind = data[pos + 4: pos + 8]
        body = data[pos + 8: pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and ctype in (2, 6) and interlace == 0, (depth, ctype, interlace)
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    raw = zlib.decompress(b"".join(idat))
    stride = width * ch
    out = bytearray(height * stride)
    prev = bytearray(stride)
    for y in range(height):
        ftype = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1: (y + 1) * (stride + 1)])
        if ftype == 1:
            for i in range(ch, stride):
                line[i] = (line[i] + line[i - ch]) & 255
        elif ftype == 2:
            line = bytearray((a + b) & 255 for a, b in zip(line, prev))
        elif ftype == 3:
            for i in range(stride):
                left = line[i - ch] if i >= ch else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif ftype == 4:
            for i in range(stride):
                a = line[i - ch] if i >= ch else 0
                b = prev[i]
                c = prev[i - ch] if i >= ch else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        out[y * stride: (y + 1) * stride] = line
        prev = line
    return width, height, ch, bytes(out)


def pixels(png: bytes) -> np.ndarray:
    w, h, ch, raw = decode_png(png)
    return np.frombuffer(raw, dtype=np.uint8).reshape(h, w, ch)[:, :, :3]


def test_png_decoder_matches_known_image():
    # a 3x2 RGB image, every row with another filter (None, Sub, Up; Paeth and Average below)
    rows = [bytes([10, 20, 30, 40, 50, 60, 70, 80, 90]), bytes([1, 2, 3, 4, 5, 6, 7, 8, 9])]
    raw = b"\x00" + rows[0] + b"\x01" + bytes([1, 2, 3, 3, 3, 3, 3, 3, 3])
    ihdr = struct.pack(">IIBBBBB", 3, 2, 8, 2, 0, 0, 0)

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    assert decode_png(png)[3] == rows[0] + rows[1]
    for ftype in (2, 3, 4):  # Up, Average, Paeth: encode row 1 against row 0 and decode back
        enc = bytearray()
        for i, x in enumerate(rows[1]):
            a = rows[1][i - 3] if i >= 3 else 0
            b = rows[0][i]
            c = rows[0][i - 3] if i >= 3 else 0
            if ftype == 2:
                pred = b
            elif ftype == 3:
                pred = (a + b) >> 1
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            enc.append((x - pred) & 255)
        raw = b"\x00" + rows[0] + bytes([ftype]) + bytes(enc)
        png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
        assert decode_png(png)[3] == rows[0] + rows[1], ftype


CHROMIUM_FLAGS = (
    "--headless=new", "--no-sandbox", "--disable-gpu-sandbox", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-dev-shm-usage", "--window-size=800,600", "--force-device-scale-factor=1",
    # WebGL without a GPU: ANGLE on SwiftShader (--use-gl=swiftshader gives no context here)
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
)


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium)")
    if not os.path.exists(CHROMEDRIVER):
        pytest.skip(f"{CHROMEDRIVER} not installed (apt-get install chromium-driver)")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as exc:
        pytest.skip(f"selenium not installed (pip install selenium): {exc}")

    profile = tempfile.mkdtemp(prefix="treedyn-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in CHROMIUM_FLAGS + (f"--user-data-dir={profile}",):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(120)
    driver.set_script_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def no_console_errors(driver):
    logs = driver.get_log("browser")
    bad = [e for e in logs if e["level"] in ("SEVERE", "WARNING")]
    assert bad == [], bad


def open_page(driver, path):
    driver.get("file://" + os.path.abspath(path))
    for _ in range(600):
        if driver.execute_script("return !!window.treedynViewer"):
            break
        time.sleep(0.05)
    assert driver.execute_script("return !window.treedynViewer.error"), driver.execute_script("return treedynViewer.error")
    # a WebGL context was made and has drawn
    assert driver.execute_script("return !!treedynViewer.renderer.getContext() && treedynViewer.state.frames > 0")
    no_console_errors(driver)


def canvas_png(driver) -> bytes:
    from selenium.webdriver.common.by import By

    return driver.find_element(By.ID, "canvas").screenshot_as_png


def set_slider(driver, value):
    driver.execute_script("var s = document.getElementById('time'); s.value = arguments[0];"
                          "s.dispatchEvent(new Event('input', {bubbles: true}));", str(value))


def changed(a, b) -> float:
    return float(np.any(a != b, axis=2).mean())


def test_browser_arm7(browser, tmp_path):
    from selenium.webdriver.common.by import By

    model = td.load("arm7")
    out = tmp_path / "arm7.html"
    assert write_html(model, sine_traj(model, 5.0, 200.0), str(out)) == []
    open_page(browser, out)
    assert browser.execute_script("return treedynViewer.state.webgl2") is True
    # it plays on its own, in real time, and at the chosen speed
    # simulated time follows the frames' clock (state.lastMs), whatever the frame rate, which
    # SwiftShader keeps low
    def advance(speed):
        t0, m0 = browser.execute_script("return [treedynViewer.state.time, treedynViewer.state.lastMs]")
        for _ in range(200):
            time.sleep(0.05)
            t1, m1 = browser.execute_script("return [treedynViewer.state.time, treedynViewer.state.lastMs]")
            if m1 > m0 and m0 > 0 and t1 > t0:
                return (t1 - t0) / ((m1 - m0) / 1000)
        raise AssertionError("the replay did not play")

    assert advance(1) == pytest.approx(1.0, rel=1e-3)
    browser.execute_script("var s = document.getElementById('speed'); s.value = '0.25';"
                           "s.dispatchEvent(new Event('change'));")
    assert advance(0.25) == pytest.approx(0.25, rel=1e-3)
    play = browser.find_element(By.ID, "play")
    assert play.text == "Pause"
    play.click()
    assert play.text == "Play"
    assert browser.execute_script("return treedynViewer.state.playing") is False
    browser.execute_script("var s = document.getElementById('speed'); s.value = '4';"
                           "s.dispatchEvent(new Event('change'));")
    assert browser.execute_script("return treedynViewer.state.speed") == 4

    set_slider(browser, 0.5)
    assert browser.find_element(By.ID, "time-label").text.startswith("0.500")
    first = pixels(canvas_png(browser))
    assert first.shape[0] > 300 and first.shape[1] > 600
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50  # background, grid, shaded links
    # the arm's blue links are there
    assert np.any((first[:, :, 2].astype(int) - first[:, :, 0] > 60) & (first[:, :, 2] > 100))
    # the sun casts shadows: without them, the pixels that change all get lighter
    sun = "treedynViewer.scene.children.find(function (o) { return o.type === 'DirectionalLight'; })"
    browser.execute_script(sun + ".castShadow = false; treedynViewer.render()")
    unshadowed = pixels(canvas_png(browser))
    browser.execute_script(sun + ".castShadow = true; treedynViewer.render()")
    assert changed(pixels(canvas_png(browser)), first) < 0.001
    diff = np.any(unshadowed != first, axis=2)
    assert diff.mean() > 0.002
    assert unshadowed[diff].astype(int).sum() > first[diff].astype(int).sum()
    set_slider(browser, 3.2)
    assert browser.find_element(By.ID, "time-label").text.startswith("3.200")
    second = pixels(canvas_png(browser))
    assert changed(first, second) > 0.002
    set_slider(browser, 0.5)  # and back: the same picture again
    assert changed(pixels(canvas_png(browser)), first) < 0.001

    # the stick-figure toggle and an orbit drag change the picture; no errors on the way
    browser.find_element(By.ID, "stick").click()
    with_stick = pixels(canvas_png(browser))
    browser.find_element(By.ID, "stick").click()
    assert changed(with_stick, first) > 0.0005
    from selenium.webdriver.common.action_chains import ActionChains

    canvas = browser.find_element(By.ID, "canvas")
    ActionChains(browser).move_to_element(canvas).click_and_hold().move_by_offset(80, 30).release().perform()
    time.sleep(0.1)
    assert changed(pixels(canvas_png(browser)), first) > 0.01
    no_console_errors(browser)


WALL_AND_BAR = """<robot name="probe">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="wall"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><box size="0.1 1 1"/></geometry><material name="blue"/></visual></link>
  <joint name="j" type="revolute"><parent link="wall"/><child link="bar"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="bar"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="2 0.2 0.2"/></geometry><material name="red"/></visual></link>
</robot>"""


def test_browser_depth_correct_overlap(browser, tmp_path):
    """A red bar through a blue wall, seen from +x: the bar's near half covers the wall, the
    wall covers the bar's far half. Drawing either link whole over the other (a painter's order)
    gets one of the two probes wrong; a depth buffer gets both right."""
    model = td.Model.from_urdf(WALL_AND_BAR)
    out = tmp_path / "probe.html"
    assert write_html(model, Traj([0.0, 1.0], [[0.0], [0.0]]), str(out)) == []
    open_page(browser, out)
    browser.execute_script("treedynViewer.pause(); treedynViewer.setCamera([3, 0.4, 1.2], [0, 0, 0.3])")
    img = pixels(canvas_png(browser)).astype(int)

    def probe(p):
        x, y, z = browser.execute_script("return treedynViewer.project(arguments[0])", p)
        assert 0 < z < 1
        return img[int(round(y)), int(round(x))]

    near = probe([0.6, 0.0, 0.4])  # the top of the bar in front of the wall
    far = probe([-0.6, 0.0, 0.4])  # the top of the bar behind the wall
    assert near[0] > near[2] + 60, near  # red
    assert far[2] > far[0] + 60, far  # blue: the wall
    no_console_errors(browser)


from conftest import robots_dir as _robots_dir  # noqa: E402

def _robot(*rel) -> str:
    robots = _robots_dir()
    path = os.path.join(robots or "", *rel)
    if robots is None or not os.path.exists(path):
        pytest.skip(f"example-robot-data's {rel[-1]} not installed")
    return path


def test_browser_tiago_meshes(browser, tmp_path):
    model = td.Model.from_urdf(_robot("tiago_description", "robots", "tiago.urdf"))
    out = tmp_path / "tiago.html"
    warnings = write_html(model, sine_traj(model, 2.0, 100.0, amp=0.4), str(out))
    assert warnings == []  # every mesh loaded, at full resolution
    data = page_data(out)
    assert not any(link["fallback"] for link in data["links"])
    assert {"torso_lift_link", "base_link", "head_2_link"} <= {link["name"] for link in data["links"]}
    tris = n_triangles(data)
    assert tris > 50000
    open_page(browser, out)
    browser.execute_script("treedynViewer.pause()")
    set_slider(browser, 0.2)
    a = pixels(canvas_png(browser))
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50
    assert browser.execute_script("return treedynViewer.state.drawn") >= tris  # the scene, shadows aside
    set_slider(browser, 1.4)
    assert changed(pixels(canvas_png(browser)), a) > 0.002
    no_console_errors(browser)


def walking_traj(model, distance=4.0, duration=2.0, rate=100.0):
    """A floating base that travels ``distance`` along x while the joints swing."""
    tr = sine_traj(model, duration, rate, amp=0.3)
    q = tr.q
    q[:, :7] = model.neutral()[:7]
    q[:, 0] = distance * tr.t / duration
    q[:, 2] += 0.4
    return Traj(tr.t, q)


def test_browser_floating_quadruped_follow(browser, tmp_path):
    model = td.Model.from_urdf(_robot("solo_description", "robots", "solo12.urdf"), floating_base=True)
    out = tmp_path / "solo.html"
    traj = walking_traj(model)
    assert write_html(model, traj, str(out)) == []
    data = page_data(out)
    assert data["moving"] is True and data["stick"]["names"][data["base"]] == "base_link"
    open_page(browser, out)
    browser.execute_script("treedynViewer.pause()")
    assert browser.execute_script("return treedynViewer.state.follow") is True
    set_slider(browser, 0.0)

    def base_px():
        k = int(np.argmin(np.abs(np.array(data["times"]) - browser.execute_script("return treedynViewer.state.time"))))
        pts = np.frombuffer(base64.b64decode(data["stick"]["points"]), dtype="<f4").reshape(len(data["times"]), -1, 3)
        return browser.execute_script("return treedynViewer.project(arguments[0])", pts[k, data["base"]].tolist())

    start = base_px()
    img0 = pixels(canvas_png(browser))
    set_slider(browser, 2.0)
    followed = base_px()
    # followed: the base stays where it was on the screen, 4 m further on
    assert math.hypot(followed[0] - start[0], followed[1] - start[1]) < 5, (start, followed)
    img_follow = pixels(canvas_png(browser))
    assert changed(img_follow, img0) > 0.002  # the grid moved under it, the legs swung
    # without following, the camera stays and the robot walks off to another place on the screen
    browser.find_element("id", "follow").click()
    assert browser.execute_script("return treedynViewer.state.follow") is False
    set_slider(browser, 0.0)
    browser.find_element("id", "reset").click()
    start = base_px()
    set_slider(browser, 2.0)
    moved = base_px()
    assert math.hypot(moved[0] - start[0], moved[1] - start[1]) > 100, (start, moved)
    assert changed(pixels(canvas_png(browser)), img_follow) > 0.002
    no_console_errors(browser)


def test_browser_mjcf_model(browser, tmp_path):
    model = td.load("humanoid")  # the bundled MJCF humanoid
    assert model.source_format == "mjcf"
    out = tmp_path / "mjcf.html"
    assert write_html(model, walking_traj(model, 1.0, 1.0), str(out)) == []
    data = page_data(out)
    kinds = [p["kind"] for p in data["parts"]]
    assert kinds.count("capsule") == 10 and kinds.count("sphere") == 3  # its 13 geoms
    open_page(browser, out)
    browser.execute_script("treedynViewer.pause()")
    assert browser.execute_script("return treedynViewer.state.meshes") is True
    set_slider(browser, 0.1)
    a = pixels(canvas_png(browser))
    set_slider(browser, 0.9)
    assert changed(pixels(canvas_png(browser)), a) > 0.0005
    no_console_errors(browser)


class ContactTraj(Traj):
    def __init__(self, t, q, points, forces, ground):
        super().__init__(t, q)
        self.contact_points = points
        self.contact_forces = forces
        self.ground = ground


def contact_traj(model, n=101):
    t = np.linspace(0.0, 1.0, n)
    q = np.tile(model.neutral(), (n, 1))
    pts = np.zeros((n, 2, 3))
    pts[:, 0] = [0.3, 0.0, -0.05]
    pts[:, 1] = [-0.3, 0.0, -0.05]
    frc = np.zeros((n, 2, 3))
    frc[:, 0, 2] = 50 * (1 + np.sin(2 * np.pi * t))  # the first one pushes up, varying
    frc[n // 2:, 1, 2] = 20.0  # the second one only in the second half
    return ContactTraj(t, q, pts, frc, (-0.05, 0.8, 0.0))


def test_write_html_contacts_ground_and_com(tmp_path):
    model = td.load("arm7")
    out = tmp_path / "c.html"
    tr = contact_traj(model)
    assert write_html(model, tr, str(out), max_fps=200) == []  # all 101 samples
    data = page_data(out)
    assert data["ground"] == {"height": -0.05}
    c = data["contacts"]
    assert c["n"] == 2
    frc = np.frombuffer(base64.b64decode(c["forces"]), dtype="<f4").reshape(-1, 2, 3)
    np.testing.assert_allclose(frc, tr.contact_forces, rtol=1e-6)
    # the CoM at each embedded sample is the model's
    com = np.frombuffer(base64.b64decode(data["com"]), dtype="<f4").reshape(-1, 3)
    np.testing.assert_allclose(com[7], model.center_of_mass(tr.q[7]), atol=1e-6)
    # without the fields: no contacts, no ground
    write_html(model, Traj(tr.t, tr.q), str(out))
    assert page_data(out)["contacts"] is None and page_data(out)["ground"] is None
    # bad shapes are named
    bad = ContactTraj(tr.t, tr.q, tr.contact_points[:, :, :2], tr.contact_forces, None)
    with pytest.raises(ValueError, match="contact_points"):
        write_html(model, bad, str(out))


def test_browser_contacts_and_offline(browser, tmp_path):
    """Contact arrows appear with their forces; and the page works with the network off (and fetches nothing)."""
    model = td.load("arm7")
    out = tmp_path / "c.html"
    write_html(model, contact_traj(model), str(out))
    browser.execute_cdp_cmd("Network.enable", {})
    browser.execute_cdp_cmd("Network.emulateNetworkConditions",
                            {"offline": True, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0})
    try:
        open_page(browser, out)
        assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
        browser.execute_script("treedynViewer.pause()")
        visible = "return treedynViewer.scene.children.filter(function (o) { return o.type === 'Group'; })" \
                  ".reduce(function (n, g) { return n + g.children.filter(function (c) {" \
                  " return c.type === 'ArrowHelper' && c.visible; }).length; }, 0)"
        set_slider(browser, 0.2)
        assert browser.execute_script(visible) == 1
        a = pixels(canvas_png(browser)).astype(int)
        set_slider(browser, 0.8)
        assert browser.execute_script(visible) == 2
        b = pixels(canvas_png(browser)).astype(int)
        orange = lambda im: ((im[:, :, 0] > 180) & (im[:, :, 1] > 80) & (im[:, :, 1] < 160) & (im[:, :, 2] < 60)).sum()  # noqa: E731
        assert orange(a) > 20 and orange(b) > 5  # 97 N, then 2.4 N and 20 N (half the robot's size per 100 N)
        assert changed(a, b) > 0.0005
        z = browser.execute_script("return treedynViewer.scene.children.find(function (o) {"
                                   " return o.type === 'GridHelper'; }).position.z")
        assert z == pytest.approx(-0.05)
        no_console_errors(browser)
    finally:
        browser.execute_cdp_cmd("Network.emulateNetworkConditions",
                                {"offline": False, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1})


# --------------------------------------------------------------------------- MJCF geoms

def _gym_xml(name: str) -> str:
    gym = pytest.importorskip("gymnasium")
    path = os.path.join(os.path.dirname(gym.__file__), "envs", "mujoco", "assets", name)
    if not os.path.exists(path):
        pytest.skip(f"gymnasium's {name} not installed")
    return path


def _check_visuals_against_mujoco(model, mj, label, seed=7):
    """Every geom MuJoCo's viewer draws (groups 0-2, planes left out) against the core's
    model.visual and the replay's Visuals made from it: at a random configuration, its name
    (MuJoCo's, or geom{id} when unnamed), its world placement (our body frame times the Visual's
    origin) against geom_xpos and geom_xmat (the axis only for capsules and cylinders, whose roll
    is free), its size against geom_size and its colour against geom_rgba (its material's where
    that is the default grey). Returns the number of geoms compared."""
    import mujoco

    rng = np.random.default_rng(seed)
    q = np.array(model.neutral(), dtype=float)
    q += rng.uniform(-0.5, 0.5, q.shape)
    q = np.asarray(model.normalize(q))
    d = mujoco.MjData(mj)
    d.qpos[:] = q
    mujoco.mj_kinematics(mj, d)
    warnings: list[str] = []
    vis = replay.parse_mjcf_visuals(model, warnings=warnings)
    assert warnings == [] and model.visual_skipped == []
    frames = np.asarray(model.frame_placements(q))
    names = list(model.frame_names)
    # MuJoCo's drawn geoms, body by body in document order
    drawn = [g for g in range(mj.ngeom) if mj.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE and mj.geom_group[g] <= 2]
    assert [v["name"] for v in model.visual] == [
        mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}" for g in drawn], label
    want: dict[int, list[int]] = {}
    for g in drawn:
        want.setdefault(int(mj.geom_bodyid[g]), []).append(g)
    assert sum(len(v) for v in vis.values()) == len(drawn) > 0
    for b, geoms in want.items():
        body = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b) or ("world" if b == 0 else f"body{b}")
        ours = vis[body]
        assert len(ours) == len(geoms), body
        for v, g in zip(ours, geoms):
            w = frames[names.index(body)] @ v.origin
            xm = d.geom_xmat[g].reshape(3, 3)
            kind = int(mj.geom_type[g])
            if kind != mujoco.mjtGeom.mjGEOM_MESH:  # (a mesh geom's xpos is its mesh's centre of mass)
                np.testing.assert_allclose(w[:3, 3], d.geom_xpos[g], atol=1e-9, err_msg=f"{label} {body}")
            if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
                assert abs(abs(w[:3, 2] @ xm[:, 2]) - 1) < 1e-9, (label, body)
                assert v.radius == pytest.approx(mj.geom_size[g][0]) and v.length == pytest.approx(2 * mj.geom_size[g][1])
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                np.testing.assert_allclose(w[:3, :3] @ w[:3, :3].T, np.eye(3), atol=1e-9)
                assert v.radius == pytest.approx(mj.geom_size[g][0])
            elif kind == mujoco.mjtGeom.mjGEOM_BOX:
                np.testing.assert_allclose(w[:3, :3], xm, atol=1e-9)
                np.testing.assert_allclose(v.size, 2 * mj.geom_size[g], rtol=1e-12)
            elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:  # a unit sphere scaled along MuJoCo's axes
                np.testing.assert_allclose(w[:3, :3], xm * mj.geom_size[g], atol=1e-9)
            elif kind == mujoco.mjtGeom.mjGEOM_MESH:
                # MuJoCo's mesh vertices (scaled, moved by refpos/refquat, re-centred on the mesh's
                # centre of mass, float32) in the world are the file's as the replay places them
                a, n = mj.mesh_vertadr[mj.geom_dataid[g]], mj.mesh_vertnum[mj.geom_dataid[g]]
                theirs = d.geom_xpos[g] + mj.mesh_vert[a:a + n] @ xm.T
                x = load_mesh(v.filename).vertices
                ours = (w[:3, :3] @ np.diag(v.scale) @ x.T).T + w[:3, 3]
                gap = np.linalg.norm(ours[:, None, :] - theirs[None, :, :], axis=2)
                assert gap.min(axis=1).max() < 1e-5 and gap.min(axis=0).max() < 1e-5, (label, body, gap.min(axis=1).max())
            else:
                raise AssertionError(f"{label}: geom type {kind} not compared")
            # MuJoCo's visualiser: the material's colour unless the geom's own is not the default grey
            rgba = mj.geom_rgba[g]
            if mj.geom_matid[g] >= 0 and np.allclose(rgba, [0.5, 0.5, 0.5, 1.0]):
                rgba = mj.mat_rgba[mj.geom_matid[g]]
            np.testing.assert_allclose(v.rgba, np.clip(rgba, 0, 1), atol=1e-6, err_msg=f"{label} {body}")
    return len(drawn)


@pytest.mark.parametrize("name", ["humanoid (bundled)", "ant.xml", "half_cheetah.xml", "hopper.xml", "walker2d.xml",
                                  "pusher.xml", "reacher.xml", "swimmer.xml"])
def test_mjcf_visuals_match_mujoco(name):
    """The drawn geoms of MJCF models (the core's Model.visual, through the replay's Visuals)
    against MuJoCo's own (see _check_visuals_against_mujoco); the old call with the XML text
    gives the same Visuals."""
    mujoco = pytest.importorskip("mujoco")
    import warnings as _w

    if name.endswith("(bundled)"):
        from treedyn import _core

        text, path = _core.bundled_models()["humanoid"], None
        mj = mujoco.MjModel.from_xml_string(text)
    else:
        path = _gym_xml(name)
        text = open(path, encoding="utf-8").read()
        mj = mujoco.MjModel.from_xml_path(path)
    with _w.catch_warnings():
        _w.simplefilter("ignore")
        model = td.Model.from_mjcf(path or text)
    _check_visuals_against_mujoco(model, mj, name)
    # parse_mjcf_visuals(text, path) (its old form) reads the same geoms through the core
    a, b = replay.parse_mjcf_visuals(text, path), replay.parse_mjcf_visuals(model)
    assert a.keys() == b.keys()
    for k in a:
        assert [(v.kind, v.rgba, v.radius, v.length, v.size) for v in a[k]] == [(v.kind, v.rgba, v.radius, v.length, v.size) for v in b[k]]
        assert all(np.array_equal(x.origin, y.origin) for x, y in zip(a[k], b[k]))


INCLUDED = """<mujoco>
  <asset>
    <material name="red" rgba="0.9 0.1 0.1 1"/>
    <material name="teal" rgba="0 0.6 0.6 0.8"/>
  </asset>
  <worldbody>
    <body name="arm" pos="0 0 1" euler="0 20 0">
      <joint name="shoulder" axis="0 1 0"/>
      <geom name="upper" type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" material="red"/>
      <body pos="0.3 0 0">
        <joint name="elbow" axis="0 1 0"/>
        <geom type="box" size="0.05 0.03 0.02" pos="0.1 0 0" euler="0 0 30" class="tinted"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

MAIN = """<mujoco model="visual-include-replicate">
  <default>
    <default class="tinted"><geom material="teal"/></default>
  </default>
  <include file="parts/arm.xml"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <geom name="post" type="cylinder" fromto="1 1 0 1 1 0.5" size="0.02" rgba="0.2 0.2 0.9 1"/>
    <frame pos="0 -1 0.2" euler="0 0 45">
      <replicate count="3" offset="0.2 0 0" euler="0 0 10">
        <body name="leaf" pos="0 0 0.1">
          <joint name="hinge" axis="1 0 0"/>
          <geom name="blade" type="ellipsoid" size="0.05 0.02 0.01" material="red" rgba="0.1 0.8 0.1 1"/>
          <geom type="sphere" size="0.015" pos="0 0.03 0" class="tinted"/>
          <geom name="ghost" type="sphere" size="0.2" group="4"/>
        </body>
      </replicate>
    </frame>
  </worldbody>
</mujoco>
"""


def test_mjcf_visuals_of_included_and_replicated_geoms_match_mujoco(tmp_path):
    """A model whose materials and arm are in an included file, with a <replicate> of three
    bodies in a <frame>: every drawn geom against MuJoCo's (names, placements, sizes, colours),
    and the replay draws them all."""
    mujoco = pytest.importorskip("mujoco")
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "arm.xml").write_text(INCLUDED)
    main = tmp_path / "main.xml"
    main.write_text(MAIN)
    mj = mujoco.MjModel.from_xml_path(str(main))
    with pytest.warns(UserWarning, match="collision geoms"):
        model = td.Model.from_mjcf(str(main))
    n = _check_visuals_against_mujoco(model, mj, "include+replicate", seed=3)
    assert n == 2 + 1 + 3 * 2  # upper, the box, post; blade and a sphere per replica
    assert {v["frame"] for v in model.visual} == {"world", "arm", "body2", "leaf0", "leaf1", "leaf2"}
    out = tmp_path / "r.html"
    assert write_html(model, sine_traj(model, duration=0.2, rate=20.0), str(out)) == []
    kinds = [p["kind"] for p in page_data(out)["parts"]]
    assert sorted(kinds) == sorted(["capsule", "box", "cylinder"] + ["sphere"] * 6)


MESH_MJCF = """<mujoco>
  <compiler meshdir="assets"/>
  <asset>
    <mesh name="slab" file="slab.obj" scale="1 2 0.5" refpos="0.1 0.05 0" refquat="0.9 0.1 0.3 -0.2"/>
    <mesh name="plain" file="slab.obj"/>
  </asset>
  <worldbody>
    <body name="link" pos="0.2 0 0.5" euler="10 0 0">
      <joint name="j" axis="0 1 0"/>
      <geom type="mesh" mesh="slab" pos="0 0.1 0" euler="0 30 0" rgba="0.3 0.3 0.3 1"/>
    </body>
    <body name="free" pos="1 0 1">
      <freejoint align="ALIGN"/>
      <geom type="mesh" mesh="plain" euler="0 0 20"/>
      <geom type="box" size="0.05 0.04 0.03" pos="0.2 0.1 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def _write_slab(path):
    """A box 0.4 x 0.2 x 0.1 off the origin, as an OBJ (8 vertices, 12 triangles)."""
    lo, hi = np.array([0.1, -0.1, 0.0]), np.array([0.5, 0.1, 0.1])
    corners = [[(hi if (k >> i) & 1 else lo)[i] for i in range(3)] for k in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    lines = [f"v {x} {y} {z}" for x, y, z in corners]
    for a, b, c, e in quads:
        lines += [f"f {a + 1} {b + 1} {c + 1}", f"f {a + 1} {c + 1} {e + 1}"]
    path.write_text("\n".join(lines) + "\n")


def test_mjcf_mesh_visuals_match_mujoco_and_an_aligned_free_body_keeps_them(tmp_path):
    """Mesh geoms (scale, refpos, refquat, the geom's own pose) are drawn where MuJoCo has the
    mesh's vertices. A free body aligned to its inertial frame (align="true") has its geoms
    re-expressed in that frame: at each model's initial configuration they are where the
    unaligned model has them."""
    mujoco = pytest.importorskip("mujoco")
    (tmp_path / "assets").mkdir()
    _write_slab(tmp_path / "assets" / "slab.obj")
    models = {}
    for align in ("false", "true"):
        main = tmp_path / f"mesh_{align}.xml"
        main.write_text(MESH_MJCF.replace("ALIGN", align))
        with pytest.warns(UserWarning, match="collision geoms"):
            models[align] = td.Model.from_mjcf(str(main))
    mj = mujoco.MjModel.from_xml_path(str(tmp_path / "mesh_false.xml"))
    model = models["false"]
    assert _check_visuals_against_mujoco(model, mj, "meshes", seed=5) == 3
    assert model.visual[0]["file"] == str(tmp_path / "assets" / "slab.obj")
    world = {}
    for align, m in models.items():
        fr = np.asarray(m.frame_placements(m.initial_configuration))
        names = list(m.frame_names)
        world[align] = [fr[names.index(v["frame"])] @ v["placement"] for v in m.visual]
    assert not np.allclose(models["true"].visual[1]["placement"], models["false"].visual[1]["placement"])
    for a, b in zip(world["false"], world["true"]):
        np.testing.assert_allclose(b, a, atol=1e-12)


def test_dm_control_humanoid_visuals_match_mujoco():
    """dm_control's humanoid.xml includes its materials (common/materials.xml): its geoms'
    colours are those materials', as MuJoCo draws them."""
    mujoco = pytest.importorskip("mujoco")
    dm_control = pytest.importorskip("dm_control")
    path = os.path.join(os.path.dirname(dm_control.__file__), "suite", "humanoid.xml")
    if not os.path.exists(path):
        pytest.skip("dm_control's humanoid.xml not installed")
    import warnings as _w

    mj = mujoco.MjModel.from_xml_path(path)
    with _w.catch_warnings():
        _w.simplefilter("ignore")
        model = td.Model.from_mjcf(path)
    assert _check_visuals_against_mujoco(model, mj, "dm_control humanoid") > 10
    # its body geoms take the included material "self" (not MuJoCo's default grey)
    assert sum(1 for g in range(mj.ngeom) if mj.geom_matid[g] >= 0) > 10
    assert all(not np.allclose(v["rgba"], [0.5, 0.5, 0.5, 1.0]) for v in model.visual)


def test_a_y_up_dae_is_drawn_in_its_own_axes_as_pinocchio_reads_it():
    """example-robot-data's go1 trunk (a Y_UP Collada file): the replay's vertices are the ones
    Pinocchio's mesh loader (coal, through assimp) gives, not turned to Z up."""
    coal = pytest.importorskip("coal")
    from conftest import robots_dir

    root = robots_dir()
    if root is None:
        pytest.skip("example-robot-data is not installed")
    path = os.path.join(root, "go1_description", "meshes", "trunk.dae")
    assert "Y_UP" in open(path, errors="replace").read()
    ours = load_mesh(path).vertices
    ref = np.asarray(coal.MeshLoader().load(path, np.ones(3)).vertices())
    np.testing.assert_allclose(ours.min(0), ref.min(0), atol=1e-6)
    np.testing.assert_allclose(ours.max(0), ref.max(0), atol=1e-6)
    # the trunk is left-right symmetric in these axes
    assert abs(ours[:, 1].min() + ours[:, 1].max()) < 1e-3
