"""Collision meshes as contact candidates: the vertices of their convex hulls, against trimesh's
``convex_hull.vertices`` (qhull) on every STL, OBJ and COLLADA (.dae, trimesh through pycollada)
collision mesh of example-robot-data's URDFs, and a small .dae box in centimetres written here; MJCF mesh geoms (scale, refpos, refquat, MuJoCo's re-centring) against MuJoCo's own hulls
(its mesh graph) and geom frames (the gymnasium and dm_control wheels' MJCF files hold no
colliding mesh geom: checked here, so the MJCF meshes are example-robot-data's STL files);
``Model.collision`` shows them, and the skipped-geometry warnings name only what is really
skipped."""

import collections
import glob
import os
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import treedyn as td
from conftest import robots_dir

trimesh = pytest.importorskip("trimesh")

# formats the core reads for collision (and so the ones compared here)
READ = (".stl", ".obj", ".dae")


def _same_points(ours, ref, tol):
    """Whether two point sets are equal to ``tol`` (each point of one within tol of one of the other)."""
    ours, ref = np.asarray(ours, float), np.asarray(ref, float)
    if ours.shape != ref.shape:
        return False
    d = np.linalg.norm(ours[:, None, :] - ref[None, :, :], axis=2)
    return bool(d.min(axis=1).max() <= tol and d.min(axis=0).max() <= tol)


def _outside(points, hull_vertices):
    """Signed distances (m) of points outside the convex hull of hull_vertices (qhull's facet
    planes; negative inside)."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(hull_vertices, qhull_options="Qt").equations
    return (eq[:, :3] @ np.asarray(points, float).T + eq[:, 3:]).max(axis=0)


def _dae_unit(path):
    """A COLLADA file's ``<asset><unit meter>`` (1 when absent)."""
    for _, el in ET.iterparse(path, events=("end",)):
        tag = el.tag.rsplit("}", 1)[-1]
        if tag == "unit" and el.get("meter"):
            return float(el.get("meter"))
        if tag == "asset":
            break
    return 1.0


def _mesh_vertices(path, scale):
    """The mesh file's vertices as trimesh reads them, rounded to float32 (as the core, assimp in
    Pinocchio, and MuJoCo store them; STL is float32 already), then scaled. A COLLADA file's
    vertices are not rounded after trimesh has placed them by their nodes (pycollada reads the
    numbers and the transform elements in float32, as the core does, and trimesh applies them in
    double precision), and are multiplied by its ``<unit meter>``, which the core applies and
    trimesh only records."""
    mesh = trimesh.load(path, force="mesh")
    if path.lower().endswith(".dae"):
        return np.asarray(mesh.vertices, dtype=float) * _dae_unit(path) * np.asarray(scale, float)
    return np.asarray(mesh.vertices, dtype=np.float32).astype(float) * np.asarray(scale, float)


# a vertex of one hull and not of the other lies this close to the other's surface: qhull (in
# trimesh) merges nearly coplanar facets, keeping or dropping points within ~1e-9 of them
NEAR = 5e-9


def check_hull(ours, path, scale):
    """Our hull vertices of the mesh file against trimesh's ``convex_hull.vertices``: the same
    set to 1e-9 (True), or (False) every vertex in one and not the other within NEAR of the
    other hull's surface; and every vertex of the mesh inside ours to NEAR."""
    v = _mesh_vertices(path, scale)
    ref = trimesh.convex.convex_hull(v).vertices
    assert _outside(v, ours).max() <= NEAR, (path, scale)
    if _same_points(ours, ref, 1e-9):
        return True
    for a, b in ((ours, ref), (ref, ours)):
        d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2).min(axis=1)
        lone = a[d > 1e-9]
        if len(lone) == 0:
            continue
        sd = _outside(lone, b)
        assert np.abs(sd).max() <= NEAR, (path, scale, len(ours), len(ref), sd.min(), sd.max())
    return False


def _urdf_collision_meshes(path):
    """{(link, resolved file, scale)} of a URDF's <collision> meshes, and the count per extension."""
    from treedyn.replay import resolve_mesh_path

    out, exts = [], collections.Counter()
    root = ET.parse(path).getroot()
    for link in root.iter("link"):
        for c in link.findall("collision"):
            for m in c.iter("mesh"):
                fn = m.get("filename")
                ext = os.path.splitext(fn)[1].lower()
                exts[ext] += 1
                scale = tuple(float(x) for x in (m.get("scale") or "1 1 1").split())
                out.append((link.get("name"), resolve_mesh_path(fn, os.path.dirname(path)), scale, ext))
    return out, exts


ROBOTS = robots_dir()


@pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")
def test_hull_vertices_of_every_example_robot_data_collision_mesh_match_trimesh():
    urdfs = sorted(glob.glob(os.path.join(ROBOTS, "**", "*.urdf"), recursive=True))
    assert len(urdfs) > 50
    results, counts, refused = {}, [], []
    for path in urdfs:
        meshes, _ = _urdf_collision_meshes(path)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m = td.Model.from_urdf(path)
        except td.ModelError as e:  # a URDF the reader refuses (an impossible inertia): not ours here
            refused.append(str(e))
            continue
        geoms = [g for g in m.collision if g["shape"] == "mesh"]
        wanted = [x for x in meshes if x[3] in READ and x[1] is not None]
        # every readable mesh is kept, and only the others are skipped
        assert len(geoms) == len(wanted), (path, len(geoms), len(wanted), m.collision_skipped[:3])
        assert not [s for s in m.collision_skipped if any(f"{e}'" in s.lower() for e in READ)], m.collision_skipped
        for g in geoms:
            scales = {x[2] for x in wanted if x[0] == g["name"] and os.path.samefile(x[1], g["source"])}
            assert scales, (path, g["name"], g["source"])
            # a link with the same file at two scales: the geom is one of them
            ok = []
            for scale in scales:
                key = (os.path.realpath(g["source"]), scale)
                if key not in results:
                    try:
                        results[key] = check_hull(g["vertices"], g["source"], scale)
                    except AssertionError:
                        if len(scales) == 1:
                            raise
                        continue
                ok.append(key)
            assert ok, (path, g["name"])
            counts.append(len(g["vertices"]))
    assert len(refused) <= 3, refused
    assert len(counts) > 700 and len(results) > 250
    same = sum(results.values())
    dae = {k: r for k, r in results.items() if k[0].lower().endswith(".dae")}
    # every .dae collision file of example-robot-data (89 of them, in 205 <collision> elements)
    assert len({k[0] for k in dae}) >= 85, len(dae)
    print(f"\n{len(counts)} STL/OBJ/DAE collision geoms, {len(results)} distinct (file, scale): {same} with the same "
          f"hull vertices as trimesh to 1e-9, the others within {NEAR} m; of them {len(dae)} .dae (file, scale) "
          f"({len({k[0] for k in dae})} files), {sum(dae.values())} the same to 1e-9; hull vertices per geom: median "
          f"{int(np.median(counts))}, max {max(counts)}")


def test_the_gymnasium_and_dm_control_files_hold_no_colliding_mesh_geom():
    # (so that the MJCF mesh check below uses example-robot-data's meshes instead)
    mujoco = pytest.importorskip("mujoco")
    import dm_control
    import gymnasium

    files = sorted(glob.glob(os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", "*.xml")))
    files += sorted(glob.glob(os.path.join(os.path.dirname(dm_control.__file__), "suite", "*.xml")))
    assert len(files) > 25
    n_mesh = 0
    for f in files:
        try:
            m = mujoco.MjModel.from_xml_path(f)
        except ValueError:  # (dm_control's included common files)
            continue
        colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        n_mesh += int(np.sum(m.geom_type[colliding] == mujoco.mjtGeom.mjGEOM_MESH))
    assert n_mesh == 0


@pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")
def test_mjcf_mesh_geoms_have_mujocos_hulls_and_geom_frames():
    mujoco = pytest.importorskip("mujoco")
    names = ["solo_description/meshes/stl/with_foot/solo_foot.stl", "solo_description/meshes/stl/with_foot/solo_lower_leg_right_side.stl",
             "solo_description/meshes/stl/solo12/solo12_hip_fe_fl.stl", "panda_description/meshes/collision/link1.stl",
             "panda_description/meshes/collision/hand.stl"]
    paths = [os.path.join(ROBOTS, n) for n in names]
    paths = [p for p in paths if os.path.isfile(p)]
    assert len(paths) == len(names)
    assets = "".join(
        f'<mesh name="m{k}" file="{p}" scale="{1 + 0.1 * k} {1 - 0.05 * k} {1 + 0.2 * k}"'
        + (f' refpos="0.01 -0.02 {0.005 * k}" refquat="0.9 0.1 {-0.2 + 0.1 * k} 0.3"' if k % 2 else "") + "/>"
        for k, p in enumerate(paths))
    bodies = "".join(
        f'<body name="b{k}" pos="{k} 0 1" euler="{10 * k} 20 -30"><freejoint/>'
        f'<geom type="mesh" mesh="m{k}" pos="0.1 {0.02 * k} -0.03" euler="-15 {5 * k} 40"/></body>'
        for k in range(len(paths)))
    xml = f'<mujoco model="meshes"><asset>{assets}</asset><worldbody>{bodies}</worldbody></mujoco>'
    mj = mujoco.MjModel.from_xml_string(xml)
    m = td.Model.from_mjcf(xml)
    assert m.collision_skipped == []
    geoms = m.collision
    assert [g["shape"] for g in geoms] == ["mesh"] * len(paths)
    for k, g in enumerate(geoms):
        assert g["body"] == k + 1 and g["name"] == f"b{k}"
        # MuJoCo's geom frame (moved to the mesh's centre of mass and principal axes)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, mj.geom_quat[k])
        np.testing.assert_allclose(g["placement"][:3, 3], mj.geom_pos[k], atol=1e-9)
        np.testing.assert_allclose(g["placement"][:3, :3], R.reshape(3, 3), atol=1e-7)
        # MuJoCo's hull (mesh graph: numvert, numface, vert_edgeadr, vert_globalid, ...)
        mid = mj.geom_dataid[k]
        adr, nv = mj.mesh_graphadr[mid], mj.mesh_graph[mj.mesh_graphadr[mid]]
        ids = mj.mesh_graph[adr + 2 + nv: adr + 2 + 2 * nv]
        hull = mj.mesh_vert[mj.mesh_vertadr[mid] + ids].astype(float)
        # in the body frame, where the candidates are: ours exactly as placed, MuJoCo's (float32)
        # through its geom frame
        ours = g["vertices"] @ g["placement"][:3, :3].T + g["placement"][:3, 3]
        theirs = hull @ R.reshape(3, 3).T + mj.geom_pos[k]
        allv = mj.mesh_vert[mj.mesh_vertadr[mid]: mj.mesh_vertadr[mid] + mj.mesh_vertnum[mid]].astype(float)
        allv = allv @ R.reshape(3, 3).T + mj.geom_pos[k]
        # MuJoCo keeps its mesh in float32 after re-centring: 1e-7 of the size, not 1e-9
        tol = 1e-7 * np.abs(allv).max()
        assert _outside(allv, ours).max() <= tol
        for a, b in ((ours, theirs), (theirs, ours)):
            d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2).min(axis=1)
            lone = a[d > tol]
            if len(lone):
                assert np.abs(_outside(lone, b)).max() <= tol, (paths[k], len(ours), len(theirs))


def _write_cube_stl(path, half):
    """A binary STL of the box [-half, half] (12 outward triangles)."""
    c = np.array([[(1 if k & 1 else -1), (1 if k & 2 else -1), (1 if k & 4 else -1)] for k in range(8)], float) * half
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    tris = [t for q in quads for t in ([q[0], q[1], q[2]], [q[0], q[2], q[3]])]
    rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = c[np.array(tris)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + np.uint32(len(tris)).tobytes() + rec.tobytes())


def test_model_collision_lists_mesh_geoms_and_only_real_skips_are_warned(tmp_path):
    import pickle

    _write_cube_stl(tmp_path / "pkg" / "meshes" / "foot.stl", np.array([0.05, 0.04, 0.03]))
    urdf = tmp_path / "pkg" / "urdf" / "r.urdf"
    urdf.parent.mkdir(parents=True)
    text = """<robot name="r"><link name="base">
      <inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
      <collision><origin xyz="0 0 -0.1"/><geometry><mesh filename="package://pkg/meshes/foot.stl" scale="2 2 2"/></geometry></collision>
      <collision><geometry><sphere radius="0.1"/></geometry></collision>
      <collision><geometry><mesh filename="package://pkg/meshes/gone.stl"/></geometry></collision></link></robot>"""
    urdf.write_text(text)
    m = td.Model.from_urdf(str(urdf), floating_base=True)
    geoms = m.collision
    assert [g["shape"] for g in geoms] == ["mesh", "sphere"]
    mesh = geoms[0]
    assert mesh["name"] == "base" and mesh["body"] == 1 and mesh["source"].endswith("foot.stl")
    np.testing.assert_array_equal(mesh["placement"][:3, 3], [0, 0, -0.1])
    assert mesh["vertices"].shape == (8, 3)
    np.testing.assert_allclose(np.abs(mesh["vertices"]), np.tile(np.float32([0.05, 0.04, 0.03]).astype(float) * 2, (8, 1)))
    assert geoms[1]["radius"] == 0.1
    # the candidates: 8 hull vertices (radius 0) then the sphere's centre
    cands = m.contact_candidates
    assert len(cands) == 9 and all(r == 0 for _, _, r in cands[:8]) and cands[8][2] == 0.1
    # only the missing mesh is skipped, and the simulator names it
    assert len(m.collision_skipped) == 1 and "gone.stl" in m.collision_skipped[0] and "not found" in m.collision_skipped[0]
    with pytest.warns(UserWarning, match="skips 1 collision geometry.*gone.stl"):
        td.simulate(m, [0, 0, 1, 1, 0, 0, 0], t_span=0.01, ground=td.Ground())
    # a pickled model finds its meshes again
    back = pickle.loads(pickle.dumps(m))
    np.testing.assert_array_equal(back.collision[0]["vertices"], mesh["vertices"])
    # XML text: package_dirs says where packages are
    s = td.Model.from_urdf(text, package_dirs=[str(tmp_path)])
    assert [g["shape"] for g in s.collision] == ["mesh", "sphere"]
    assert [g["shape"] for g in td.Model.from_urdf(text).collision] == ["sphere"]
    # td.load passes package_dirs on (URDF only)
    assert [g["shape"] for g in td.load(text, package_dirs=[str(tmp_path)]).collision] == ["mesh", "sphere"]
    with pytest.raises(ValueError, match="package_dirs applies to URDF only"):
        td.load("<mujoco/>", package_dirs=[str(tmp_path)])


def _write_box_dae(path, node_xf, unit):
    """A COLLADA box [0, 10] x [0, 20] x [0, 30] (file units) as 12 triangles, with a point no face
    uses, under the scene node transform ``node_xf`` (nested in a node translated by (0, 0, 5))."""
    c = [(x, y, z) for z in (0, 30) for y in (0, 20) for x in (0, 10)] + [(100, 100, 100)]
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    p = " ".join(str(i) for q in quads for i in (q[0], q[1], q[2], q[0], q[2], q[3]))
    pos = " ".join(f"{x} {y} {z}" for x, y, z in c)
    path.write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter="{unit}"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="box-mesh"><mesh>
    <source id="box-pos"><float_array id="box-pos-array" count="{3 * len(c)}">{pos}</float_array>
      <technique_common><accessor source="#box-pos-array" count="{len(c)}" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#box-vtx" offset="0"/><p>{p}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="Scene"><node><translate>0 0 5</translate>
    <node>{node_xf}<instance_geometry url="#box-mesh"/></node></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>""")


def test_a_collada_box_in_centimetres_has_exactly_its_corners(tmp_path):
    # the box in cm, turned by a <matrix> (x -> y, y -> -x) and moved: p = 0.01 (t + R p_file)
    _write_box_dae(tmp_path / "box.dae", "<matrix>0 -1 0 1  1 0 0 2  0 0 1 3  0 0 0 1</matrix>", "0.01")
    urdf = f"""<robot name="r"><link name="base">
      <inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
      <collision><geometry><mesh filename="{tmp_path / 'box.dae'}"/></geometry></collision></link></robot>"""
    m = td.Model.from_urdf(urdf)
    assert m.collision_skipped == []
    (g,) = m.collision
    assert g["shape"] == "mesh" and g["source"].endswith("box.dae")
    corners = np.array([(1 - y, 2 + x, 5 + 3 + z) for z in (0, 30) for y in (0, 20) for x in (0, 10)], float) * 0.01
    # sorted by z, then y, then x, as the hull vertices are
    corners = corners[np.lexsort((corners[:, 0], corners[:, 1], corners[:, 2]))]
    np.testing.assert_array_equal(g["vertices"], corners)
    # trimesh (which leaves the unit out) agrees once the unit is applied
    assert check_hull(g["vertices"], str(tmp_path / "box.dae"), (1.0, 1.0, 1.0))
    # the URDF scale applies on top
    s = td.Model.from_urdf(urdf.replace('box.dae"/>', 'box.dae" scale="2 1 0.5"/>'))
    np.testing.assert_array_equal(s.collision[0]["vertices"], corners * [2, 1, 0.5])
    # a malformed file is skipped, naming the file, the line and the element
    (tmp_path / "bad.dae").write_text((tmp_path / "box.dae").read_text().replace('url="#box-mesh"', 'url="#gone"'))
    b = td.Model.from_urdf(urdf.replace("box.dae", "bad.dae"))
    assert b.collision == [] and len(b.collision_skipped) == 1
    assert "bad.dae: line 12: <instance_geometry>: url='#gone': no element has the id 'gone'" in b.collision_skipped[0]
