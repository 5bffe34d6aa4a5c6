"""Ground contact and joint limits through td.simulate and the CLI: a resting box carries m g, a
pushed box stops after v²/(2 μ g), the cone holds, the contact arrays and the ground go through
npz, the plot has its contact panel, RK4 is refused, skipped geometry is warned about, joint
limits hold, and ANYmal drops, lands and stands under PD with under 2 mm of penetration."""

import importlib.util
import pathlib

import numpy as np
import pytest

import treedyn as td

ROOT = pathlib.Path(__file__).resolve().parent.parent
BOX = """<mujoco model="box"><worldbody><body name="b" pos="0 0 1"><freejoint name="root"/>
  <geom type="box" size="0.2 0.15 0.1" mass="2"/></body></worldbody></mujoco>"""


def box():
    return td.Model.from_mjcf(BOX)


def test_a_resting_box_and_a_pushed_box():
    m = box()
    assert len(m.contact_candidates) == 8 and m.collision_skipped == []
    q0 = np.array([0, 0, 0.1, 1, 0, 0, 0.0])
    tr = td.simulate(m, q0, t_span=0.5, ground=td.Ground(friction=0.8))
    assert tr.info["integrator"] == "semi_implicit_euler"
    assert tr.contact_points.shape == (len(tr), 8, 3) and tr.contact_forces.shape == (len(tr), 8, 3)
    np.testing.assert_allclose(tr.contact_normal_force_total[-100:], 2 * 9.81, rtol=1e-6)
    np.testing.assert_allclose(tr.contact_normal_force_total, tr.contact_forces[:, :, 2].sum(axis=1))
    assert tr.max_penetration.max() < 1e-9
    mu = 0.5
    tr = td.simulate(m, q0, np.array([0, 0, 0, 2.0, 0, 0]), t_span=0.8, ground=td.Ground(friction=mu))
    want = 2.0**2 / (2 * mu * 9.81)
    assert abs(tr.q[-1, 0] - want) < 0.01 * want
    ft = np.linalg.norm(tr.contact_forces[:, :, :2], axis=2)
    assert np.all(ft <= mu * tr.contact_forces[:, :, 2] * (1 + 1e-12) + 1e-12)


def test_contact_arrays_and_ground_go_through_npz_and_the_plot(tmp_path):
    m = box()
    tr = td.simulate(m, [0, 0, 0.3, 1, 0, 0, 0], t_span=0.4, ground=td.Ground(0.0, 0.6, 0.2))
    path = tmp_path / "run.npz"
    tr.save(path)
    back = td.Trajectory.load(path)
    assert back.ground == td.Ground(0.0, 0.6, 0.2)
    for k in ("contact_points", "contact_forces", "contact_normal_force_total", "max_penetration"):
        np.testing.assert_array_equal(getattr(back, k), getattr(tr, k))
    with np.load(path) as z:
        np.testing.assert_array_equal(z["ground"], [0.0, 0.6, 0.2])
    fig = tr.plot()
    assert len(fig.axes) == 6  # five panels and the penetration axis
    # without a ground: no contact arrays, four panels, the npz as before
    free = td.simulate(m, [0, 0, 0.3, 1, 0, 0, 0], t_span=0.1, integrator="semi_implicit_euler")
    assert free.ground is None and free.contact_forces is None and len(free.plot().axes) == 4
    free.save(tmp_path / "free.npz")
    with np.load(tmp_path / "free.npz") as z:
        assert "ground" not in z.files and "contact_forces" not in z.files


def test_bad_settings_are_refused_and_skipped_geometry_is_named():
    m = box()
    with pytest.raises(ValueError, match="semi_implicit_euler"):
        td.simulate(m, [0, 0, 0.1, 1, 0, 0, 0], t_span=0.1, integrator="rk4", ground=td.Ground())
    with pytest.raises(ValueError, match="friction"):
        td.simulate(m, [0, 0, 0.1, 1, 0, 0, 0], t_span=0.1, ground=td.Ground(friction=-1))
    with pytest.raises(ValueError, match="treedyn.Ground"):
        td.simulate(m, [0, 0, 0.1, 1, 0, 0, 0], t_span=0.1, ground=0.0)
    mesh = BOX.replace('<geom type="box" size="0.2 0.15 0.1" mass="2"/>',
                       '<geom type="box" size="0.2 0.15 0.1" mass="2"/><geom type="ellipsoid" size="0.1 0.1 0.2" mass="0"/>')
    m = td.Model.from_mjcf(mesh)
    assert len(m.collision_skipped) == 1 and "ellipsoid" in m.collision_skipped[0]
    with pytest.warns(UserWarning, match="skips 1 collision geometry.*ellipsoid"):
        td.simulate(m, [0, 0, 0.1, 1, 0, 0, 0], t_span=0.01, ground=td.Ground())


def test_joint_limits_hold(arm):
    lo, hi = arm.lower_position_limit, arm.upper_position_limit
    q0 = 0.5 * (lo + hi) + 0.3 * (hi - lo)
    tr = td.simulate(arm, q0, t_span=1.0, joint_limits=True)
    assert np.all(tr.q >= lo - 1e-3) and np.all(tr.q <= hi + 1e-3)
    free = td.simulate(arm, q0, t_span=1.0, integrator="semi_implicit_euler")
    assert not (np.all(free.q >= lo - 1e-3) and np.all(free.q <= hi + 1e-3))


def test_cli_ground_and_joint_limits(tmp_path):
    from treedyn.cli import main

    xml = tmp_path / "box.xml"
    xml.write_text(BOX)
    out = tmp_path / "run.npz"
    assert main(["simulate", str(xml), "--duration", "0.3", "--ground", "--friction", "0.5", "--joint-limits",
                 "--q0", "0,0,0.2,1,0,0,0", "--out", str(out), "--no-progress"]) == 0
    back = td.Trajectory.load(out)
    assert back.ground == td.Ground(0.0, 0.5, 0.0)
    np.testing.assert_allclose(back.contact_normal_force_total[-1], 2 * 9.81, rtol=1e-6)
    assert main(["simulate", str(xml), "--duration", "0.1", "--ground", "--integrator", "rk4", "--no-progress"]) == 2


def test_the_quadruped_drops_lands_and_stands():
    spec = importlib.util.spec_from_file_location("quadruped_stand", ROOT / "examples" / "quadruped_stand.py")
    demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(demo)
    model, tr = demo.run(duration=1.5)
    mg = model.total_mass * 9.81
    # it landed (the base fell by about the drop) and rests on its feet
    assert tr.q[-1, 2] < tr.q[0, 2] - 0.05
    assert np.abs(tr.v[-1]).max() < 1e-2
    np.testing.assert_allclose(tr.contact_normal_force_total[-100:].mean(), mg, rtol=1e-3)
    assert tr.max_penetration.max() < 2e-3
    # only the feet touch: every candidate carrying force is on a foot's sphere
    bodies = {model.body_names[b] for (b, _, _), f in zip(model.contact_candidates, tr.contact_forces[-1]) if f[2] > 0}
    assert bodies and all("SHANK" in b or "FOOT" in b for b in bodies), bodies


def test_the_ant_reaches_the_stated_tolerance_in_every_step():
    # gymnasium's ant dropped from qpos0 with its ankles outside their ranges: redundant contacts
    # (capsule ends) and limits, its feet sliding; under the old stop on impulse changes 32 of 2000
    # steps hit the sweep cap, under plain Gauss-Seidel with the residual test 431 missed 1e-11.
    # With the active-set polish every step reaches the stated tolerance and nothing is warned about.
    import dataclasses
    import os
    import warnings

    gymnasium = pytest.importorskip("gymnasium")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ant = td.Model.from_mjcf(os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", "ant.xml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        tr = td.simulate(ant, ant.initial_configuration, t_span=2.0, dt=1e-3, joint_dynamics=True, joint_limits=True,
                         ground=td.Ground(friction=1.0))
    assert tr.contact_converged.dtype == bool and tr.contact_converged.all()
    assert (tr.contact_sweeps > 0).sum() > 1000
    # max |b| is a few m/s at most here
    assert tr.contact_residual.max() <= td._core.CONTACT_TOLERANCE_ABS + 10 * td._core.CONTACT_TOLERANCE_REL
    assert tr.contact_sweeps.max() < 200
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rest = td.simulate(box(), np.array([0, 0, 0.1, 1, 0, 0, 0.0]), t_span=0.2, ground=td.Ground())
    assert rest.contact_converged.all() and rest.contact_residual.max() <= 2 * td._core.CONTACT_TOLERANCE_ABS
    # a step that did not converge is warned about, with its time and the largest residual
    bad = dataclasses.replace(rest, contact_converged=rest.contact_converged.copy(), contact_residual=rest.contact_residual.copy())
    bad.contact_converged[7] = False
    bad.contact_residual[7] = 3e-5
    from treedyn.simulation import _warn_unconverged_contact

    with pytest.warns(RuntimeWarning, match=r"did not reach its tolerance within \d+ sweeps in 1 of 200 steps "
                                            r"\(first at t = 0.007 s, largest residual 3e-05 m/s\)"):
        _warn_unconverged_contact(bad)
