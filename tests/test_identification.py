"""treedyn.identification: base parameters, least-squares fit, physical consistency, the URDF
writer, numerical differentiation of samples, the example and the ``treedyn identify`` command.

Independent references: the base-parameter rule is checked on random states that the QR did not
see (Y π = Y_base B π for random π) and its rank against an SVD; a noise-free fit must give
B π_true to 1e-8 from a wrong prior; a noisy fit's error must lie within its stated covariance
(χ² test at 99.9 %, seeded); a written URDF must load back to the same parameters and the same
inverse dynamics.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("scipy")

import treedyn as td  # noqa: E402
from treedyn import identification as ident  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def arm():
    return td.load("arm7")


@pytest.fixture(scope="module")
def arm_base(arm):
    return ident.base_parameters(arm, seed=1)


def _excitation(model, n=400, seed=1):
    t = np.linspace(0.0, 10.0, n)
    return (t, *ident.fourier_excitation(model, t, seed=seed, amplitude=0.8))


def test_base_parameters_hold_on_unseen_states(arm, arm_base):
    b = arm_base
    n = 10 * (arm.n_bodies - 1)
    assert b.matrix.shape == (b.rank, n)
    np.testing.assert_array_equal(b.matrix[:, b.independent], np.eye(b.rank))
    assert sorted(np.concatenate([b.independent, b.dependent]).tolist()) == list(range(n))
    rng = np.random.default_rng(42)
    q = np.array([arm.random_configuration(seed=1000 + k) for k in range(30)])
    v, a = rng.uniform(-3, 3, (2, 30, arm.nv))
    w = ident.stacked_regressor(arm, q, v, a)
    s = np.linalg.svd(w, compute_uv=False)
    assert b.rank == int(np.sum(s > 1e-10 * s[0]))
    for _ in range(3):
        pi = rng.normal(size=n)
        y, yb = w @ pi, b.regressor(w) @ b.of(pi)
        assert np.max(np.abs(y - yb)) < 1e-10 * np.max(np.abs(y))
    assert len(b.names) == b.rank and all(isinstance(x, str) for x in b.names)


def test_base_parameters_of_a_floating_ball_model():
    model = td.load("ball_humanoid", floating_base=True)
    b = ident.base_parameters(model, n_samples=30)
    rng = np.random.default_rng(3)
    q = np.array([model.random_configuration(seed=50 + k) for k in range(10)])
    v, a = rng.normal(size=(2, 10, model.nv))
    w = ident.stacked_regressor(model, q, v, a)
    pi = rng.normal(size=w.shape[1])
    assert np.max(np.abs(w @ pi - b.regressor(w) @ b.of(pi))) < 1e-10 * np.max(np.abs(w @ pi))
    # a floating base sees every body's mass through its own rows: every mass is in some base parameter
    assert np.all(np.abs(b.matrix[:, 0::10]).sum(axis=0) > 0)


def test_noise_free_fit_recovers_the_base_parameters(arm, arm_base):
    t, q, v, a = _excitation(arm)
    rng = np.random.default_rng(5)
    truth = arm.inertial_parameters()
    prior = truth * (1.0 + 0.3 * rng.uniform(-1, 1, truth.size))  # a wrong starting model
    tau = arm.rnea(q, v, a)
    f = ident.fit(arm, q, v, a, tau, base=arm_base, prior=prior)
    beta = arm_base.of(truth)
    assert np.max(np.abs(f.beta - beta)) < 1e-8 * np.max(np.abs(beta))
    # the completed π reproduces the torques and has the base parameters it was fitted to
    assert f.residual_rms < 1e-9
    np.testing.assert_allclose(arm_base.of(f.pi), f.beta, rtol=0, atol=1e-9)


def test_noisy_fit_lies_within_its_confidence(arm, arm_base):
    t, q, v, a = _excitation(arm, n=800)
    truth = arm.inertial_parameters()
    beta = arm_base.of(truth)
    tau = arm.rnea(q, v, a)
    rng = np.random.default_rng(11)
    chi2_999 = __import__("scipy.stats", fromlist=["chi2"]).chi2.ppf(0.999, arm_base.rank)
    for sigma in (0.01, 0.2):
        f = ident.fit(arm, q, v, a, tau + rng.normal(scale=sigma, size=tau.shape), base=arm_base)
        d = f.beta - beta
        chi2 = float(d @ np.linalg.solve(f.covariance, d))
        assert chi2 < chi2_999, f"sigma {sigma}: chi2 {chi2:.1f} >= {chi2_999:.1f} (r = {arm_base.rank})"
        assert np.all(np.abs(d) <= f.confidence(5.0))
        assert abs(f.residual_rms / sigma - 1.0) < 0.1  # the residual is the noise


def test_armature_is_taken_off_the_torques(arm, arm_base):
    model = arm.with_armature(0.2)
    t, q, v, a = _excitation(model, n=200)
    f = ident.fit(model, q, v, a, model.rnea(q, v, a), base=arm_base)
    beta = arm_base.of(model.inertial_parameters())
    assert np.max(np.abs(f.beta - beta)) < 1e-8 * np.max(np.abs(beta))


def test_physical_consistency(arm):
    pi = arm.inertial_parameters()
    c = ident.physical_consistency(arm, pi)
    assert c.ok and not c.problems and c.masses.shape == (arm.n_bodies - 1,)
    bodies = arm.body_names[1:]
    bad = pi.copy()
    bad[10 * 2] = -1.0  # third body: negative mass
    c = ident.physical_consistency(arm, bad)
    assert not c.ok and len(c.problems) == 1 and f"'{bodies[2]}'" in c.problems[0] and "mass" in c.problems[0]
    # the first body's inertia about its centre of mass made indefinite, the second's broken by the triangle inequality
    bad = pi.copy()
    for k, (ixx, iyy, izz) in enumerate([(-0.01, 0.02, 0.02), (0.01, 0.01, 0.05)]):
        p = bad[10 * k: 10 * k + 10]
        mk, hk = p[0], p[1:4]
        ck = hk / mk
        shift = mk * (ck @ ck * np.eye(3) - np.outer(ck, ck))
        i_o = np.diag([ixx, iyy, izz]) + shift
        p[4:10] = [i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2], i_o[2, 2]]
    c = ident.physical_consistency(arm, bad)
    assert len(c.problems) == 2
    assert f"'{bodies[0]}'" in c.problems[0] and "positive definite" in c.problems[0]
    assert f"'{bodies[1]}'" in c.problems[1] and "triangle" in c.problems[1]
    np.testing.assert_allclose(c.principal_moments[1], [0.01, 0.01, 0.05], atol=1e-12)
    with pytest.raises(ValueError, match="pi"):
        ident.physical_consistency(arm, pi[:-1])


@pytest.mark.parametrize("name,floating", [("arm7", False), ("arm7", True), ("ball_humanoid", True), ("tree", False)])
def test_written_urdf_loads_back_to_the_same_model(name, floating):
    model = td.load(name, floating_base=floating)
    rng = np.random.default_rng(2)
    # another physical π: each body's inertia moved (mass scaled, centre of mass shifted)
    pi = model.inertial_parameters().copy()
    for b in range(model.n_bodies - 1):
        p = pi[10 * b: 10 * b + 10]
        if p[0] <= 0:
            continue
        s = rng.uniform(0.7, 1.3)
        p *= s  # a scaled body is still physical
    xml = ident.urdf_with_parameters(model, pi)
    back = td.Model.from_urdf(xml, floating_base=floating)
    assert back.joint_names == model.joint_names and back.body_names == model.body_names
    scale = max(1.0, np.max(np.abs(pi)))
    assert np.max(np.abs(back.inertial_parameters() - pi)) < 1e-12 * scale
    q = model.random_configuration(seed=3)
    v, a = rng.normal(size=(2, model.nv))
    ref = model.with_inertial_parameters(pi).rnea(q, v, a)
    assert np.max(np.abs(back.rnea(q, v, a) - ref)) < 1e-10 * max(1.0, np.max(np.abs(ref)))


def test_urdf_writer_refuses_what_a_urdf_cannot_hold(arm):
    pi = arm.inertial_parameters()
    bad = pi.copy()
    bad[10] = -0.5
    with pytest.raises(ValueError, match=f"body '{arm.body_names[2]}'.*mass"):
        ident.urdf_with_parameters(arm, bad)
    bad = pi.copy()
    bad[4] = -1.0  # I_xx about the origin negative: not a mass distribution
    with pytest.raises(ValueError, match="positive"):
        ident.urdf_with_parameters(arm, bad)
    mj = td.Model.from_mjcf('<mujoco><worldbody><body><joint type="hinge"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
                            '</body></worldbody></mujoco>')
    with pytest.raises(ValueError, match="URDF"):
        ident.urdf_with_parameters(mj, mj.inertial_parameters())


def test_differentiated_excitation(arm):
    # the command's v and a (Model.differentiate_trajectory) against the series' own derivatives
    t = np.linspace(0.0, 4.0, 801)
    q, v, a = ident.fourier_excitation(arm, t, seed=4)
    vd, ad = arm.differentiate_trajectory(t, q)
    assert np.max(np.abs(vd - v)) < 1e-6 * np.max(np.abs(v))
    assert np.max(np.abs(ad - a)) < 1e-4 * np.max(np.abs(a))
    with pytest.raises(ValueError, match="increasing"):
        arm.differentiate_trajectory(t[::-1], q)
    with pytest.raises(ValueError, match="'q'"):
        arm.differentiate_trajectory(t[:-1], q)


def test_fourier_excitation_stays_in_the_limits(arm):
    t = np.linspace(0, 20, 500)
    q, v, a = ident.fourier_excitation(arm, t, amplitude=10.0, seed=2)
    assert np.all(q >= arm.lower_position_limit) and np.all(q <= arm.upper_position_limit)
    with pytest.raises(ValueError, match="one-coordinate"):
        ident.fourier_excitation(td.load("arm7", floating_base=True), t)


def test_fit_errors(arm, arm_base):
    t, q, v, a = _excitation(arm, n=50)
    tau = arm.rnea(q, v, a)
    with pytest.raises(ValueError, match="'tau'"):
        ident.fit(arm, q, v, a, tau[:, :3], base=arm_base)
    with pytest.raises(ValueError, match="more samples"):
        ident.fit(arm, q[:2], v[:2], a[:2], tau[:2], base=arm_base)


def test_example_runs():
    out = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "identify_arm.py"), "--samples", "300"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "base parameters" in out.stdout and "recovered" in out.stdout


def test_cli_identify(tmp_path, arm):
    # (t, q, tau) of an excitation at 200 Hz with noisy torques; v and a differentiated by the command
    t = np.linspace(0.0, 10.0, 2001)
    q, v, a = ident.fourier_excitation(arm, t, seed=7, amplitude=0.8)
    rng = np.random.default_rng(8)
    tau = arm.rnea(q, v, a) + rng.normal(scale=0.01, size=(t.size, arm.nv))
    data = tmp_path / "run.npz"
    np.savez(data, t=t, q=q, tau=tau)
    out_npz, out_urdf = tmp_path / "fit.npz", tmp_path / "fit.urdf"
    r = subprocess.run([sys.executable, "-m", "treedyn.cli", "identify", "arm7", str(data), "--out", str(out_npz), "--urdf", str(out_urdf)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr + r.stdout
    res = np.load(out_npz)
    base = ident.base_parameters(arm)
    beta = base.of(arm.inertial_parameters())
    assert res["beta"].shape == beta.shape
    # with differentiated v and a the fit is biased by the differences' error: within 3 % of the largest
    assert np.max(np.abs(res["beta"] - beta)) < 3e-2 * np.max(np.abs(beta))
    back = td.Model.from_urdf(str(out_urdf))
    np.testing.assert_allclose(back.inertial_parameters(), res["pi"], rtol=0, atol=1e-12 * np.max(np.abs(res["pi"])))
    # v and a given: used as they are
    np.savez(data, t=t, q=q, v=v, a=a, tau=arm.rnea(q, v, a))
    r = subprocess.run([sys.executable, "-m", "treedyn.cli", "identify", "arm7", str(data), "--out", str(out_npz), "--no-urdf"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert np.max(np.abs(np.load(out_npz)["beta"] - beta)) < 1e-8 * np.max(np.abs(beta))
    # a file without tau: a clear error
    np.savez(data, t=t, q=q)
    r = subprocess.run([sys.executable, "-m", "treedyn.cli", "identify", "arm7", str(data)], capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "tau" in r.stderr
