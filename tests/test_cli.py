"""The command line: info, check, errors and exit codes."""

import pathlib
import subprocess
import sys

import pytest

from treedyn.cli import main

MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


def test_info_prints_the_summary(capsys):
    assert main(["info", "arm7"]) == 0
    out = capsys.readouterr().out
    for text in ["treedyn_arm7", "nq, nv     7, 7", "17.3 kg", "joint7", "base_link -> link1"]:
        assert text in out


def test_check_passes_on_bundled_models(capsys):
    for name in ["arm7", "tree", "planar_base", "two_link_planar"]:
        assert main(["check", name, "--states", "2"]) == 0
        out = capsys.readouterr().out
        assert "0 failed" in out and "CRBA = RNEA columns" in out


def test_check_floating_base(capsys):
    assert main(["check", str(MODELS / "floating_body.urdf"), "--floating-base", "--states", "2"]) == 0
    assert "nq=7 nv=6" in capsys.readouterr().out


def test_errors_exit_non_zero(capsys, tmp_path):
    assert main(["info", "no_such_model"]) == 2
    assert "no bundled model named 'no_such_model'" in capsys.readouterr().err
    assert main(["info", str(tmp_path / "missing.urdf")]) == 2
    assert "no URDF file" in capsys.readouterr().err
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="b"><link name="a"><inertial><mass value="-2"/></inertial></link></robot>')
    assert main(["check", str(bad)]) == 2
    assert "negative mass -2" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["check", "arm7", "--states", "0"])


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "treedyn.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "info" in r.stdout and "check" in r.stdout


def test_simulate_writes_every_format(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    npz, csv, png = tmp_path / "run.npz", tmp_path / "run.csv", tmp_path / "run.png"
    rc = main(["simulate", "arm7", "--duration", "0.5", "--armature", "0.1", "--q0", "0,0.5,0,0,0,0,0",
               "--out", str(npz), "--out", str(csv), "--plot", str(png), "--no-progress"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "samples 501" in out and "real-time factor" in out and "relative energy drift" in out
    import numpy as np

    with np.load(npz) as z:
        assert set(z.files) == {"t", "q", "v", "a", "tau", "kinetic_energy", "potential_energy"}
        assert z["q"].shape == (501, 7)
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q0", "q1"] and "v6" in header and header[-1] == "potential_energy"
    assert png.read_bytes()[:4] == b"\x89PNG"
    # inverse dynamics of the written trajectory: zero torque (free fall) recovered
    tau = tmp_path / "tau.csv"
    assert main(["inverse-dynamics", "arm7", str(npz), "--armature", "0.1", "--use-velocities", "--out", str(tau)]) == 0
    t = np.loadtxt(tau, delimiter=",", skiprows=1)
    assert t.shape == (501, 8) and np.abs(t[:, 1:]).max() < 1e-9


def test_simulate_rejects_bad_arguments(capsys):
    assert main(["simulate", "no_such_robot"]) == 2
    assert "no bundled model named 'no_such_robot'" in capsys.readouterr().err
    assert main(["simulate", "arm7", "--q0", "1,2", "--no-progress"]) == 2
    assert "argument 'q0' has shape (2,), expected (7,)" in capsys.readouterr().err
    for bad in (["--dt", "-1"], ["--duration", "0"], ["--q0", "a,b"], ["--integrator", "leapfrog"]):
        with pytest.raises(SystemExit) as e:
            main(["simulate", "arm7", *bad])
        assert e.value.code == 2


def test_simulate_pd_and_gravity_controllers(capsys):
    assert main(["simulate", "arm7", "--duration", "0.3", "--controller", "gravity", "--q0", "0.1,0.5,0,-1,0,0.5,0",
                 "--no-progress"]) == 0
    assert "not conservative" in capsys.readouterr().out
    assert main(["simulate", "arm7", "--duration", "0.3", "--controller", "pd", "--kp", "50", "--kd", "10",
                 "--armature", "0.1", "--target", "0.2,0.2,0.2,-0.5,0,0.3,0", "--joint-dynamics", "--no-progress"]) == 0


_LINK = '<link name="{n}"><inertial><origin xyz="{c}"/><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
_JOINT = '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><origin xyz="0.3 0 0"/><axis xyz="{a}"/>{lim}</joint>'
_LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def _two_link(tmp_path, tip_mass, tip_inertia, tip_axis="0 0 1", tip_type="revolute", tip_limit=""):
    path = tmp_path / "two.urdf"
    path.write_text(
        '<robot name="two"><link name="base"/>'
        + _LINK.format(n="upper", c="0.1 0 0", m=1, i=0.01)
        + _LINK.format(n="tip", c="0 0 0", m=tip_mass, i=tip_inertia)
        + _JOINT.format(n="shoulder", t="revolute", p="base", c="upper", a="0 0 1", lim=_LIMIT)
        + _JOINT.format(n="wrist", t=tip_type, p="upper", c="tip", a=tip_axis, lim=tip_limit)
        + "</robot>"
    )
    return str(path)


def test_check_prints_the_tree_and_model_notes(tmp_path, capsys):
    assert main(["check", _two_link(tmp_path, 0.5, 1e-3, tip_limit=_LIMIT), "--states", "2"]) == 0
    out = capsys.readouterr().out
    assert "tree:\n  base  (fixed, 0 kg)\n  `-- upper  (shoulder: revolute, 1 kg)\n      `-- tip  (wrist: revolute, 0.5 kg)" in out
    assert "condition number of M over 2 random states" in out and "0 failed" in out


def test_check_reports_a_singular_mass_matrix_by_joint(tmp_path, capsys):
    assert main(["check", _two_link(tmp_path, 0, 0), "--states", "2"]) == 1
    out = capsys.readouterr().out
    assert "body 'tip' (joint 'wrist') has zero mass" in out
    assert "joint 'wrist' (revolute) has no position limits" in out
    assert "URDF: " in out and "joint 'wrist' (revolute) has no <limit>" in out
    assert "joint 'wrist': M is singular along it" in out
    assert "FAIL the forward dynamics are undefined: the joint-space inertia is singular or indefinite at joint 'wrist'" in out


def test_check_reports_tiny_masses_and_inertias(tmp_path, capsys):
    # a 10 mg point on the wrist's axis: M is singular along the spin
    assert main(["check", _two_link(tmp_path, 1e-8, 0, tip_axis="1 0 0", tip_type="continuous"), "--states", "2"]) == 1
    out = capsys.readouterr().out
    assert "body 'tip' (joint 'wrist') has a tiny mass 1e-08 kg" in out
    assert "body 'tip' (joint 'wrist') has a zero or tiny principal moment of inertia" in out
    assert "joint 'wrist': M is singular along it" in out
    # a light but sound tip is only nearly singular
    assert main(["check", _two_link(tmp_path, 1e-9, 1e-16, tip_axis="1 0 0", tip_type="continuous"), "--states", "2"]) == 0
    assert "joint 'wrist': M is nearly singular along it" in capsys.readouterr().out


def test_strict_refuses_what_the_default_fixes_up(capsys):
    suite = MODELS.parent / "crates" / "treedyn" / "tests" / "malformed"
    path = str(suite / "warn_triangle_inequality.urdf")
    assert main(["info", path]) == 0
    assert "warning: " in capsys.readouterr().err
    assert main(["info", path, "--strict"]) == 2
    assert "violates the triangle inequality" in capsys.readouterr().err


def test_info_check_and_simulate_on_the_bundled_mjcf_humanoid(tmp_path, capsys):
    models_xml = str(MODELS / "humanoid.xml")
    assert main(["info", "humanoid"]) == 0
    out = capsys.readouterr().out
    for text in ["treedyn_humanoid", "nq, nv     21, 20", "one per MJCF body and site", "free", "left_thigh/left_hip_x"]:
        assert text in out, text
    assert main(["check", models_xml, "--states", "2"]) == 0
    assert "0 failed" in capsys.readouterr().out
    npz = tmp_path / "run.npz"
    assert main(["simulate", models_xml, "--duration", "0.1", "--joint-dynamics", "--out", str(npz), "--no-progress"]) == 0
    assert "samples 101" in capsys.readouterr().out
    import numpy as np

    with np.load(npz) as z:
        assert z["q"].shape == (101, 21) and np.allclose(np.linalg.norm(z["q"][:, 3:7], axis=1), 1.0)
    assert main(["info", models_xml, "--floating-base"]) == 2
    assert "floating_base applies to URDF only" in capsys.readouterr().err


def test_rollout_writes_an_npz_with_a_summary(tmp_path, capsys):
    import json

    import numpy as np

    import treedyn as td

    out = tmp_path / "runs.npz"
    assert main(["rollout", "ball_humanoid", "--floating-base", "--n", "6", "--steps", "40", "--seed", "3",
                 "--q0-spread", "0.5", "--v0-spread", "0.2", "--controller", "gravity", "--out", str(out),
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "6 runs x 40 steps" in text and "finished 6, diverged 0, failed 0" in text and "per state-step" in text
    with np.load(out) as z:
        assert z["q"].shape == (6, 41, 43) and z["tau"].shape == (6, 40, 34) and (z["status"] == 0).all()
        summary = json.loads(str(z["summary"]))
        assert summary["n"] == 6 and summary["steps"] == 40 and summary["ok"] == 6 and summary["seed"] == 3
        q0, v0 = z["q0"], z["v0"]
        # the initial states are random_states(seed), and each run is td.simulate from its state
        model = td.load("ball_humanoid", floating_base=True)
        rq, rv = td.rollouts.random_states(model, 6, seed=3, q_spread=0.5, v_spread=0.2)
        assert np.array_equal(q0, rq) and np.array_equal(v0, rv) and np.abs(v0).max() <= 0.2
        s = td.simulate(model, q0[4], v0[4], t_span=(0.0, 40 * 1e-3), dt=1e-3, controller="gravity")
        assert np.array_equal(z["q"][4], s.q) and np.array_equal(z["v"][4], s.v)


def test_rollout_writes_memory_maps_to_a_directory_and_reports_divergence(tmp_path, capsys):
    import numpy as np

    d = tmp_path / "runs"
    assert main(["rollout", "arm7", "--n", "5", "--steps", "30", "--v0-spread", "20", "--max-speed", "21",
                 "--record", "q", "--out", str(d), "--threads", "1", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "1 threads" in text and "diverged" in text
    assert sorted(p.name for p in d.iterdir()) == ["q.npy", "rollout.npz"]
    q = np.load(d / "q.npy")
    with np.load(d / "rollout.npz") as z:
        status, samples = z["status"], z["samples"]
        assert "q" not in z.files and len(z["message"]) == 5
    assert q.shape == (5, 31, 7) and (status == 1).any() and "run " in text and "speed limit" in text
    for i in range(5):
        assert np.isfinite(q[i, :samples[i]]).all() and np.isnan(q[i, samples[i]:]).all()


def test_rollout_with_a_ground_records_the_contact_forces(tmp_path, capsys):
    """rollout --ground: boxes dropped from rest come to rest carrying m g, the contact records
    in the npz are td.rollout's; a model without collision geometry is warned about."""
    import numpy as np

    import treedyn as td

    xml = tmp_path / "box.xml"
    xml.write_text('<mujoco><worldbody><body name="b" pos="0 0 0.2"><freejoint/>'
                   '<geom type="box" size="0.1 0.1 0.05" mass="2"/></body></worldbody></mujoco>')
    out = tmp_path / "runs.npz"
    assert main(["rollout", str(xml), "--n", "3", "--steps", "800", "--q0-spread", "0", "--v0-spread", "0.3",
                 "--ground", "--friction", "0.5", "--record", "q,contact_normal_force_total,max_penetration",
                 "--out", str(out), "--no-progress"]) == 0
    assert "with semi_implicit_euler" in capsys.readouterr().out
    r = td.Rollout.load(out)
    assert r.contact_normal_force_total.shape == (3, 801) and r.contact_forces is None
    assert np.allclose(r.contact_normal_force_total[:, -1], 2 * 9.81, rtol=1e-6)
    assert (r.max_penetration[:, -1] < 2e-3).all()
    model = td.Model.from_mjcf(xml.read_text())
    q0, v0 = td.rollouts.random_states(model, 3, seed=0, q_spread=0.0, v_spread=0.3)
    ref = td.rollout(model, q0, v0, steps=800, dt=1e-3, ground=td.Ground(friction=0.5),
                     record=("q", "contact_normal_force_total"))
    assert np.array_equal(ref.q, r.q) and np.array_equal(ref.contact_normal_force_total, r.contact_normal_force_total)
    with pytest.warns(UserWarning, match="no contact candidates"):
        assert main(["rollout", "humanoid", "--n", "2", "--steps", "2", "--ground", "--no-progress"]) == 0


def test_rollout_rejects_bad_arguments(capsys):
    assert main(["rollout", "arm7", "--n", "0", "--no-progress"]) == 2
    assert "number of runs must be positive" in capsys.readouterr().err
    assert main(["rollout", "arm7", "--n", "2", "--record", "q,a", "--no-progress"]) == 2
    assert "'record': unknown 'a'" in capsys.readouterr().err
    assert main(["rollout", "arm7", "--n", "2", "--q0-spread", "-1", "--no-progress"]) == 2
    assert "spreads must be finite and non-negative" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["rollout", "arm7", "--integrator", "dopri5"])


def test_info_check_and_simulate_a_gripper_with_mimic(tmp_path, capsys):
    """pybullet's xarm6_with_gripper: five joints mimic drive_joint; with --mimic the model has the
    7 independent coordinates, info shows each mimic joint's rule, check passes, simulate runs on
    q (7,) and writes the tree's motion into the replay."""
    pybullet_data = pytest.importorskip("pybullet_data")
    import numpy as np

    path = str(pathlib.Path(pybullet_data.getDataPath()) / "xarm" / "xarm6_with_gripper.urdf")
    assert main(["info", path, "--mimic"]) == 0
    out = capsys.readouterr().out
    assert "nq, nv     7, 7 independent (5 mimic joints; the tree's 12, 12)" in out
    assert "left_finger_joint" in out and "mimic: q = 1 * drive_joint" in out
    assert main(["info", path]) == 0
    captured = capsys.readouterr()
    assert "nq, nv     12, 12" in captured.out and "mimics joint 'drive_joint'" in captured.err
    assert main(["check", path, "--mimic", "--states", "2"]) == 0
    out = capsys.readouterr().out
    assert "0 failed" in out and "mimics drive_joint: q = 1 q_drive_joint + 0" in out
    npz, html = tmp_path / "run.npz", tmp_path / "run.html"
    rc = main(["simulate", path, "--mimic", "--duration", "0.2", "--q0", "0,0.3,-0.5,0,0.4,0,0.6",
               "--out", str(npz), "--html", str(html), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "samples 201" in out and "relative energy drift" in out
    with np.load(npz) as z:
        assert z["q"].shape == (201, 7)
    assert html.stat().st_size > 1000
    # a q0 of the tree's size is refused, naming the argument and the expected shape
    assert main(["simulate", path, "--mimic", "--duration", "0.1", "--q0", ",".join(["0"] * 12), "--no-progress"]) == 2
    assert "(7,)" in capsys.readouterr().err


def test_ctrl_c_ends_with_one_line_and_code_130(tmp_path):
    """SIGINT during a long rollout: exit code 130 and one line on stderr, no traceback."""
    import signal
    import subprocess
    import time

    p = subprocess.Popen([sys.executable, "-m", "treedyn.cli", "rollout", "arm7", "--n", "20000", "--steps", "100000",
                          "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    time.sleep(3.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, err)
    assert err.strip().endswith("treedyn rollout: interrupted") and "Traceback" not in err, err
