"""Models pickle (``Model.__reduce__``) and copy: the model read again from its source text, load
options, the files an MJCF read (includes, meshes) and its gravity and armature gives bit for bit
the same rnea, aba and crba and the same metadata as the original, for URDF and MJCF, strings and
files, mimic, floating base and modified models; also in another process, in another folder, with
the mesh and include files gone."""

import copy
import os
import pickle
import subprocess
import sys
import warnings

import numpy as np
import pytest

import treedyn as td

from test_mimic import GRIPPER, MJCF as MIMIC_MJCF

META = ("name", "nq", "nv", "nq_tree", "nv_tree", "n_bodies", "joint_names", "joint_types", "body_names", "frame_names",
        "parents", "frame_bodies", "mimic_joints", "warnings", "source_xml", "source_path", "source_format")
ARRAYS = ("gravity", "armature", "lower_position_limit", "upper_position_limit", "velocity_limit", "effort_limit",
          "damping", "friction", "stiffness", "spring_reference", "body_masses", "body_coms", "body_inertias",
          "coupling_matrix")


def quiet(f, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*args, **kw)


def assert_same(a: td.Model, b: td.Model, seed: int = 0) -> None:
    """Equal metadata, bit-identical arrays, and bit-identical rnea, aba, crba at seeded states."""
    for k in META:
        assert getattr(a, k) == getattr(b, k), k
    for k in ARRAYS:
        x, y = getattr(a, k), getattr(b, k)
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), k
    # the drawn geoms, mesh files where they were (not where a rebuild from the pickled bytes read them)
    assert len(a.visual) == len(b.visual) and a.visual_skipped == b.visual_skipped
    for x, y in zip(a.visual, b.visual):
        assert x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x), (x, y)
    rng = np.random.default_rng(seed)
    for i in range(3):
        q = a.random_configuration(seed=seed + i)
        v, x = rng.normal(size=(2, a.nv))
        assert np.array_equal(a.rnea(q, v, x), b.rnea(q, v, x))
        assert np.array_equal(a.aba(q, v, x), b.aba(q, v, x))
        assert np.array_equal(a.crba(q), b.crba(q))


def round_trip(m: td.Model) -> td.Model:
    b = pickle.loads(pickle.dumps(m))
    assert type(b) is td.Model and b is not m
    return b


# an MJCF whose inertias come from a mesh file (an off-centre box, OBJ) in meshdir, with an include
OBJ = "\n".join(["# box 0.2 x 0.1 x 0.3 m, centred at (0.05, 0, 0.1)"]
                + [f"v {0.05 + sx * 0.1} {sy * 0.05} {0.1 + sz * 0.15}" for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
                + ["f 1 3 4", "f 1 4 2", "f 5 6 8", "f 5 8 7", "f 1 2 6", "f 1 6 5", "f 3 7 8", "f 3 8 4", "f 1 5 7",
                   "f 1 7 3", "f 2 4 8", "f 2 8 6"]) + "\n"
MESH_MJCF = """<mujoco model="meshy">
  <compiler meshdir="assets"/>
  <include file="parts/assets.xml"/>
  <worldbody>
    <body name="base"><joint name="j0" type="hinge" axis="0 0 1" armature="0.01"/>
      <geom type="mesh" mesh="box" density="800"/>
      <body name="arm" pos="0.3 0 0"><joint name="j1" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/></body>
    </body>
  </worldbody>
</mujoco>"""
ASSETS = """<mujoco><asset><mesh name="box" file="box.obj"/></asset></mujoco>"""


@pytest.fixture
def mesh_model_dir(tmp_path):
    d = tmp_path / "robot"
    (d / "assets").mkdir(parents=True)
    (d / "parts").mkdir()
    (d / "assets" / "box.obj").write_text(OBJ)
    (d / "parts" / "assets.xml").write_text(ASSETS)
    (d / "meshy.xml").write_text(MESH_MJCF)
    return d


def test_urdf_strings_files_floating_and_mimic_round_trip(tmp_path):
    arm = td.load("arm7")
    assert_same(arm, round_trip(arm))
    path = tmp_path / "arm7.urdf"
    path.write_text(td.bundled_model_xml("arm7"))
    from_file = td.Model.from_urdf(str(path))
    back = round_trip(from_file)
    assert back.source_path == str(path)
    assert_same(from_file, back)
    floating = td.Model.from_urdf(str(path), floating_base=True)
    assert floating.nq == arm.nq + 7
    assert_same(floating, round_trip(floating), seed=3)
    mimic = quiet(td.Model.from_urdf, GRIPPER, mimic=True)
    assert mimic.nq == 1 and mimic.mimic_joints
    assert_same(mimic, round_trip(mimic), seed=5)
    independent = quiet(td.Model.from_urdf, GRIPPER)
    assert independent.nq == 3 and independent.warnings
    assert_same(independent, round_trip(independent))
    ball = td.load("ball_humanoid")
    assert_same(ball, round_trip(ball), seed=7)


def test_modified_models_keep_gravity_and_armature():
    arm = td.load("arm7")
    g = np.array([0.3, -1.2, -9.7])
    arma = np.linspace(0.01, 0.07, arm.nv)
    m = arm.with_gravity(g).with_armature(arma)
    back = round_trip(m)
    assert np.array_equal(back.gravity, g) and np.array_equal(back.armature, arma)
    assert_same(m, back)
    # the original's gravity is not what the copy carries: the round trip keeps the modification
    assert not np.array_equal(arm.rnea(arm.neutral(), np.zeros(7), np.zeros(7)), back.rnea(arm.neutral(), np.zeros(7), np.zeros(7)))
    u = td.Model.from_urdf(td.bundled_model_xml("arm7"), gravity=[0.0, 0.0, -1.62])
    assert np.array_equal(round_trip(u).gravity, [0.0, 0.0, -1.62])


def test_mjcf_bundled_and_mimic_round_trip():
    h = quiet(td.load, "humanoid")
    assert_same(h, round_trip(h), seed=11)
    coupled = td.Model.from_mjcf(MIMIC_MJCF, mimic=True)
    assert_same(coupled, round_trip(coupled))
    free = quiet(td.Model.from_mjcf, MIMIC_MJCF)
    back = round_trip(free)
    assert back.warnings == free.warnings and len(back.warnings) == 3
    assert_same(free, back)


def test_mjcf_with_mesh_and_include_files_survives_their_removal(mesh_model_dir):
    path = str(mesh_model_dir / "meshy.xml")
    m = quiet(td.Model.from_mjcf, path)
    # the mesh sets the inertia (800 kg/m³ · 0.006 m³, vertices in float32) and the armature of j0
    assert abs(m.body_masses[1] / (800 * 0.2 * 0.1 * 0.3) - 1) < 1e-6 and m.armature[0] == 0.01
    data = pickle.dumps(m)
    assert_same(m, pickle.loads(data))
    # the files gone: read again from the pickled bytes
    for f in ("assets/box.obj", "parts/assets.xml", "meshy.xml"):
        os.remove(mesh_model_dir / f)
    back = pickle.loads(data)
    assert_same(m, back)
    assert [v["file"] for v in back.visual if v["shape"] == "mesh"] == [str(mesh_model_dir / "assets" / "box.obj")]
    # a mesh changed on disk is not read: the pickled bytes are
    (mesh_model_dir / "assets").mkdir(exist_ok=True)
    (mesh_model_dir / "assets" / "box.obj").write_text(OBJ.replace("0.15", "0.25"))
    assert_same(m, pickle.loads(data))
    # and the rebuilt model pickles again (it carries the files' bytes)
    assert_same(m, round_trip(back))


def test_mjcf_string_with_include_relative_to_the_working_directory(mesh_model_dir, monkeypatch):
    monkeypatch.chdir(mesh_model_dir)
    m = quiet(td.Model.from_mjcf, MESH_MJCF)
    data = pickle.dumps(m)
    monkeypatch.chdir(mesh_model_dir.parent)
    assert_same(m, pickle.loads(data))


def test_unpickled_in_another_process_without_the_files(mesh_model_dir, tmp_path):
    m = quiet(td.Model.from_mjcf, str(mesh_model_dir / "meshy.xml")).with_gravity([0, 0, -3.0])
    blob = tmp_path / "model.pkl"
    blob.write_bytes(pickle.dumps(m))
    for f in ("assets/box.obj", "parts/assets.xml"):
        os.remove(mesh_model_dir / f)
    q = m.random_configuration(seed=1)
    v = np.array([0.3, -0.7])
    script = ("import pickle, sys, numpy as np; m = pickle.load(open(sys.argv[1], 'rb')); "
              "q, v = np.array(sys.argv[2].split(','), float), np.array(sys.argv[3].split(','), float); "
              "print(repr([m.aba(q, v, np.zeros(2)).tolist(), m.gravity.tolist()]))")
    out = subprocess.run([sys.executable, "-c", script, str(blob), ",".join(map(repr, q.tolist())), ",".join(map(repr, v.tolist()))],
                         cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    a, g = eval(out)
    assert a == m.aba(q, v, np.zeros(2)).tolist()
    assert g == [0.0, 0.0, -3.0]


def test_copy_and_deepcopy():
    m = td.load("arm7").with_armature(0.1)
    for c in (copy.copy(m), copy.deepcopy(m), copy.deepcopy([m])[0]):
        assert c is not m
        assert_same(m, c)


def test_refusals_name_the_problem(mesh_model_dir):
    # the files' bytes are kept from loading: a model pickles after its mesh is gone
    m = quiet(td.Model.from_mjcf, str(mesh_model_dir / "meshy.xml"))
    os.remove(mesh_model_dir / "assets" / "box.obj")
    assert_same(m, round_trip(m))
    # a mesh that cannot be read refuses the load, naming the file
    with pytest.raises(td.ModelError, match=r"box\.obj"):
        quiet(td.Model.from_mjcf, str(mesh_model_dir / "meshy.xml"))
    # a state whose source no longer gives the pickled model
    _, (state,) = td.load("arm7").__reduce__()
    state = dict(state, xml=state["xml"].replace('<mass value="', '<mass value="1', 1))
    with pytest.raises(ValueError, match="reads again as another model"):
        td.models._model_from_state(state)
    with pytest.raises(ValueError, match="state version 9"):
        td.models._model_from_state(dict(state, version=9))
    with pytest.raises(ValueError, match="the state has no 'xml'"):
        td.models._model_from_state({"version": 1, "format": "urdf"})
