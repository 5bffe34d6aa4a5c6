"""Simulation from Python: integrators, controllers, trajectories, files, errors."""

import numpy as np
import pytest

import treedyn as td


@pytest.fixture
def arm():
    return td.load("arm7").with_armature(0.1)


def test_free_fall_conserves_energy_and_samples_every_dt(arm):
    q0 = arm.neutral()
    q0[1] = 0.5
    tr = td.simulate(arm, q0, t_span=(0.0, 2.0), dt=1e-3)
    assert len(tr) == 2001 and tr.q.shape == (2001, 7) and tr.tau.shape == (2001, 7)
    np.testing.assert_allclose(tr.t, np.linspace(0, 2, 2001), atol=1e-12)
    assert tr.energy_drift() < 1e-7
    # recorded accelerations are the forward dynamics of the recorded states
    k = 1234
    np.testing.assert_allclose(tr.a[k], arm.aba(tr.q[k], tr.v[k], tr.tau[k]), atol=1e-9)
    np.testing.assert_allclose(tr.kinetic_energy[k], arm.kinetic_energy(tr.q[k], tr.v[k]))


@pytest.mark.parametrize("integrator", ["euler", "semi_implicit_euler", "rk4", "dopri5"])
def test_every_integrator_agrees_with_a_fine_reference(arm, integrator):
    q0 = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0])
    ref = td.simulate(arm, q0, t_span=0.5, dt=1e-4)
    dt = 1e-4 if integrator in ("euler", "semi_implicit_euler") else 5e-3
    tr = td.simulate(arm, q0, t_span=0.5, dt=dt, integrator=integrator, rtol=1e-10, atol=1e-12)
    tol = {"euler": 1e-2, "semi_implicit_euler": 1e-2, "rk4": 1e-6, "dopri5": 1e-6}[integrator]
    np.testing.assert_allclose(tr.q[-1], ref.q[-1], atol=tol)


def test_floating_base_quaternion_stays_unit():
    body = td.load("floating_body", floating_base=True).with_gravity([0, 0, 0])
    tr = td.simulate(body, v0=[3, -2, 1, 0.1, 0.2, 0.3], t_span=3.0, dt=1e-3)
    norms = np.linalg.norm(tr.q[:, 3:7], axis=1)
    assert np.max(np.abs(norms - 1)) < 1e-12
    h = np.array([body.momentum(q, v) for q, v in zip(tr.q[::300], tr.v[::300])])
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), atol=1e-9)


def test_controllers(arm):
    q0 = np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0])
    still = td.simulate(arm, q0, t_span=1.0, controller="gravity")
    assert np.abs(still.q - q0).max() < 1e-9
    target = np.full(7, 0.2)
    pd = td.simulate(arm, q0, t_span=5.0, controller=td.controllers.PD(200, 40, q_target=target), joint_dynamics=True)
    assert np.abs(pd.q[-1] - target).max() < 1e-2
    # a Python callable gives the same run as the built-in gravity compensation
    cb = td.simulate(arm, q0, t_span=0.2, controller=lambda t, q, v: arm.gravity_forces(q))
    np.testing.assert_allclose(cb.q, td.simulate(arm, q0, t_span=0.2, controller="gravity").q, atol=1e-12)
    # computed torque tracks a reference
    t = np.linspace(0, 2, 201)
    qr = 0.3 * np.sin(2 * t[:, None] + np.arange(7))
    ct = td.controllers.ComputedTorque(100, 20, t, qr, v=0.6 * np.cos(2 * t[:, None] + np.arange(7)),
                                       a=-1.2 * np.sin(2 * t[:, None] + np.arange(7)))
    tr = td.simulate(arm, qr[0], 0.6 * np.cos(np.arange(7)), t_span=2.0, controller=ct)
    assert np.abs(tr.q[-1] - qr[-1]).max() < 1e-4


def test_inverse_dynamics_trajectory_recovers_applied_torque(arm):
    tau = np.array([5.0, -3.0, 2.0, 1.0, -0.5, 0.3, 0.1])
    tr = td.simulate(arm, np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0]), t_span=1.0,
                     controller=td.controllers.Constant(tau))
    np.testing.assert_allclose(td.inverse_dynamics_trajectory(arm, tr.t, tr.q, tr.v, tr.a), np.tile(tau, (len(tr), 1)),
                               atol=1e-9)
    np.testing.assert_allclose(arm.inverse_dynamics_trajectory(tr.t, tr.q), np.tile(tau, (len(tr), 1)), atol=5e-3)


def test_divergence_raises_with_the_partial_trajectory(arm):
    with pytest.raises(td.SimulationError, match=r"diverged at t = 0\.50\d* s") as e:
        td.simulate(arm, t_span=2.0, controller=lambda t, q, v: np.full(7, 1e12 if t > 0.5 else 0.0))
    tr = e.value.trajectory
    assert isinstance(tr, td.Trajectory) and 400 < len(tr) < 600


def test_python_controller_errors_propagate(arm):
    with pytest.raises(ZeroDivisionError):
        td.simulate(arm, t_span=0.1, controller=lambda t, q, v: 1 / 0)
    with pytest.raises(ValueError, match=r"controller\(t, q, v\)"):
        td.simulate(arm, t_span=0.1, controller=lambda t, q, v: np.zeros(3))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(dt=-1e-3), "argument 'dt'"),
        (dict(t_span=(1.0, 0.0)), "t_span"),
        (dict(q0=np.zeros(3)), r"argument 'q0' has shape \(3,\), expected \(7,\)"),
        (dict(v0=[np.nan] * 7), "argument 'v0' holds a non-finite value"),
        (dict(integrator="leapfrog"), "'leapfrog' is not one of"),
        (dict(controller="hover"), "unknown controller 'hover'"),
        (dict(controller=td.controllers.PD(kp=np.ones(3))), r"argument 'kp' has shape \(3,\)"),
    ],
)
def test_bad_arguments(arm, kwargs, match):
    with pytest.raises(ValueError, match=match):
        td.simulate(arm, **kwargs)


def test_save_and_load_round_trip(arm, tmp_path):
    tr = td.simulate(arm, t_span=0.05)
    for name in ("run.npz", "run.csv"):
        tr.save(tmp_path / name)
        back = td.Trajectory.load(tmp_path / name)
        for key in ("t", "q", "v", "a", "tau", "kinetic_energy", "potential_energy"):
            np.testing.assert_allclose(getattr(back, key), getattr(tr, key), rtol=1e-15, atol=1e-300)
    with pytest.raises(ValueError, match="extension must be .npz or .csv"):
        tr.save(tmp_path / "run.txt")


def test_progress_callback_is_called(arm):
    seen = []
    td.simulate(arm, t_span=0.5, progress=seen.append)
    assert seen and 0 < seen[-1] <= 1 and seen == sorted(seen)


def test_plot_writes_a_png(arm, tmp_path):
    pytest.importorskip("matplotlib")
    tr = td.simulate(arm, t_span=0.2)
    tr.plot(tmp_path / "run.png", joint_names=arm.joint_names)
    data = (tmp_path / "run.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_the_energy_panel_reports_a_change_not_a_drift_at_the_limits(arm):
    # the limits' impacts take energy away: the panel says how much, not a "drift" of the integrator
    pytest.importorskip("matplotlib")
    q0 = np.zeros(arm.nq)
    q0[1] = 0.5
    limited = td.simulate(arm, q0, t_span=1.0, joint_limits=True)
    assert limited.energy[-1] < limited.energy[0] - 1.0
    title = limited.plot().axes[3].get_title()
    assert title.startswith("energy ") and "joint limits" in title, title
    free = td.simulate(arm, q0, t_span=0.2)
    assert free.plot().axes[3].get_title().startswith("relative energy drift")
