"""treedyn.identification: base parameters, least-squares fit, physical consistency, the URDF
writer, numerical differentiation of samples, the example and the ``treedyn identify`` command.

Independent references: the base-parameter rule is checked on random states that the QR did not
see (Y π = Y_base B π for random π) and its rank against an SVD; a noise-free fit must give
B π_true to 1e-8 from a wrong prior; a noisy fit's error must lie within its stated covariance
(χ² test at 99.9 %, seeded); a written URDF must load back to the same parameters and the same
inverse dynamics. The consistent fit's covariance: a Monte Carlo over noise and priors drawn as
the prior says, the least-squares covariance where the prior is weak, and (JᵀJ)⁻¹ inverted
directly where that is accurate.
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


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    # the fits here are many small solves: BLAS threads only wait on each other, and on a loaded
    # 2-core machine they made the Monte Carlo below 25 times slower (101 s against 4 s)
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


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
    assert "consistent fit" in out.stdout and "consistent parameters physically consistent" in out.stdout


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
    assert "fit: consistent" in r.stdout and "least squares'" in r.stdout and "moved from the least-squares fit" in r.stdout
    res = np.load(out_npz)
    assert str(res["fit"]) == "consistent" and bool(res["consistent"])
    # the std printed and written are the consistent fit's own: never above the least squares', and
    # the largest base parameter's printed ± is 3 of them
    assert "the consistent fit's own covariance" in r.stdout
    assert np.all(res["beta_std"] <= res["beta_std_least_squares"] * (1 + 1e-9))
    assert np.min(res["beta_std"] / res["beta_std_least_squares"]) < 0.99
    assert res["pi_covariance"].shape == (res["pi"].size,) * 2
    top = int(np.argmax(np.abs(res["beta"])))
    line = next(x for x in r.stdout.splitlines() if x.strip().startswith(f"{res['beta'][top]:+.6g} ±"))
    assert float(line.split("±")[1].split()[0]) == float(f"{3 * res['beta_std'][top]:.2g}")
    assert res["pi_least_squares"].shape == res["pi"].shape and float(res["residual_rms"]) < 1.03 * float(res["residual_rms_least_squares"])
    base = ident.base_parameters(arm)
    beta = base.of(arm.inertial_parameters())
    assert res["beta"].shape == beta.shape
    # with differentiated v and a the fit is biased by the differences' error: within 3 % of the largest
    assert np.max(np.abs(res["beta"] - beta)) < 3e-2 * np.max(np.abs(beta))
    back = td.Model.from_urdf(str(out_urdf), strict=True)
    np.testing.assert_allclose(back.inertial_parameters(), res["pi"], rtol=0, atol=1e-12 * np.max(np.abs(res["pi"])))
    # the URDF simulates: 1 s falling from the excitation's start, finite, and its energy kept by RK4
    traj = td.simulate(back, q[0], np.zeros(back.nv), t_span=(0.0, 1.0), dt=1e-3, integrator="rk4")
    e = traj.kinetic_energy + traj.potential_energy
    assert np.all(np.isfinite(traj.q)) and np.max(np.abs(e - e[0])) < 1e-6 * max(1.0, np.max(np.abs(e)))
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


# --- the physically consistent fit (fit_consistent): log-Cholesky coordinates, geometric prior ---


def test_pseudo_inertia_of_point_masses_and_round_trip():
    # closed form: a point mass m at p has J = m [p; 1][p; 1]ᵀ; two of them add
    rng = np.random.default_rng(20)
    pts, ms = rng.normal(size=(2, 3)), rng.uniform(0.5, 2.0, 2)
    pi = np.zeros(10)
    for m, p in zip(ms, pts):
        i_o = m * (p @ p * np.eye(3) - np.outer(p, p))
        pi += np.concatenate([[m], m * p, [i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2], i_o[2, 2]]])
    ref = sum(m * np.outer(np.append(p, 1.0), np.append(p, 1.0)) for m, p in zip(ms, pts))
    np.testing.assert_allclose(ident.pseudo_inertia(pi)[0], ref, rtol=0, atol=1e-12)
    x = rng.normal(size=30)
    np.testing.assert_allclose(ident.parameters_from_pseudo_inertia(ident.pseudo_inertia(x)), x, rtol=0, atol=1e-14)


def test_log_cholesky_coordinates_and_their_jacobian(arm):
    rng = np.random.default_rng(21)
    theta = rng.normal(size=(5, 10))
    pi, dpi = ident.from_log_cholesky(theta, jacobian=True)
    # every θ is a consistent body: positive definite pseudo-inertia, which is what physical_consistency checks
    assert np.all(np.linalg.eigvalsh(ident.pseudo_inertia(pi))[:, 0] > 0)
    np.testing.assert_allclose(ident.log_cholesky(pi), theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ident.from_log_cholesky(theta)[0::10], np.exp(2 * theta[:, 0]), rtol=1e-14)
    # the chain rule through J(θ) against central differences
    h = 1e-6
    fd = np.zeros_like(dpi)
    for k in range(10):
        e = np.zeros(10)
        e[k] = h
        fd[:, :, k] = ((ident.from_log_cholesky(theta + e) - ident.from_log_cholesky(theta - e)) / (2 * h)).reshape(5, 10)
    assert np.max(np.abs(fd - dpi)) < 1e-7 * np.max(np.abs(dpi))
    truth = arm.inertial_parameters()
    np.testing.assert_allclose(ident.from_log_cholesky(ident.log_cholesky(truth)), truth, rtol=0, atol=1e-14)
    bad = truth.copy()
    bad[20] = -1.0
    with pytest.raises(ValueError, match="body 2: the pseudo-inertia is not positive definite"):
        ident.log_cholesky(bad)


def test_geometric_distance_is_frame_and_unit_free(arm):
    rng = np.random.default_rng(22)
    pi0 = arm.inertial_parameters()
    pi = ident.from_log_cholesky(ident.log_cholesky(pi0) + 0.02 * rng.normal(size=(7, 10)))
    d = ident.geometric_distance(pi, pi0)
    assert d.shape == (7,) and np.all(d > 0)
    np.testing.assert_allclose(ident.geometric_distance(pi0, pi0), 0.0, atol=1e-12)
    # a body scaled by k: ‖log(k 1₄)‖ = 2 |log k|
    np.testing.assert_allclose(ident.geometric_distance(3.0 * pi0, pi0), 2 * np.log(3.0), rtol=1e-12)
    # both bodies moved to another frame (J ↦ T J Tᵀ, T = [[R, p], [0, 1]]): the same distance
    angle = rng.normal(size=3)
    ax = angle / np.linalg.norm(angle)
    k = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    rot = np.eye(3) + np.sin(0.7) * k + (1 - np.cos(0.7)) * k @ k
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, rng.normal(size=3)
    moved = [ident.parameters_from_pseudo_inertia(t @ ident.pseudo_inertia(x) @ t.T) for x in (pi, pi0)]
    np.testing.assert_allclose(ident.geometric_distance(*moved), d, rtol=1e-9)


def test_objective_jacobian_by_finite_differences(arm):
    # the residuals fit_consistent minimises (data rows and the log-metric prior) and their analytic Jacobian
    rng = np.random.default_rng(23)
    n = 70
    rw = np.triu(rng.normal(size=(n, n)))
    c = rng.normal(size=n)
    j0 = ident.pseudo_inertia(arm.inertial_parameters())
    l0inv = np.linalg.inv(np.linalg.cholesky(j0))
    x = (ident.log_cholesky(arm.inertial_parameters()) + 0.2 * rng.normal(size=(7, 10))).reshape(-1)
    r, jac = ident._objective(x, rw, c, 0.3, l0inv, 0.7)
    assert r.shape == (140,) and jac.shape == (140, 70)
    h = 1e-6
    fd = np.column_stack([(ident._objective(x + h * e, rw, c, 0.3, l0inv, 0.7)[0]
                           - ident._objective(x - h * e, rw, c, 0.3, l0inv, 0.7)[0]) / (2 * h) for e in np.eye(70)])
    assert np.max(np.abs(fd - jac)) < 1e-6 * np.max(np.abs(jac))
    # the prior rows' squares sum to w Σ_b (geometric distance)²
    d = ident.geometric_distance(ident.from_log_cholesky(x.reshape(7, 10)), arm.inertial_parameters())
    np.testing.assert_allclose(np.sum(r[70:] ** 2), 0.7 ** 2 * np.sum(d ** 2), rtol=1e-10)  # sqrt_w = 0.7


def test_consistent_prior(arm):
    truth = arm.inertial_parameters()
    np.testing.assert_array_equal(ident.consistent_prior(truth), truth)  # consistent bodies are kept
    rng = np.random.default_rng(0)
    wrong = truth * (1.0 + 0.3 * rng.uniform(-1, 1, truth.size))
    assert not ident.physical_consistency(arm, wrong).ok
    fixed = ident.consistent_prior(wrong)
    assert ident.physical_consistency(arm, fixed).ok
    np.testing.assert_allclose(fixed[0::10], wrong[0::10], rtol=1e-14)  # masses and centres of mass kept
    np.testing.assert_allclose(fixed[1::10], wrong[1::10], rtol=1e-12, atol=1e-15)
    massless = truth.copy()
    massless[30:40] = 0.0
    ball = ident.consistent_prior(massless)[30:40]
    assert np.isclose(ball[0], 1e-3 * np.min(truth[0::10])) and np.all(ball[1:4] == 0)


def _check_consistent(model, f):
    # mass > 0, pseudo-inertia positive definite, triangle inequality, for every body
    assert f.consistency.ok, f.consistency.problems
    assert np.all(f.pi[0::10] > 0)
    assert np.all(np.linalg.eigvalsh(ident.pseudo_inertia(f.pi))[:, 0] > 0)
    e = f.consistency.principal_moments
    assert np.all(e[:, 0] + e[:, 1] >= e[:, 2])
    assert f.method == "consistent" and f.unconstrained.method == "least-squares"


def test_consistent_fit_recovers_noise_free_base_parameters(arm, arm_base):
    t, q, v, a = _excitation(arm)
    truth = arm.inertial_parameters()
    prior = truth * (1.0 + 0.3 * np.random.default_rng(5).uniform(-1, 1, truth.size))  # a wrong, inconsistent start
    seen = []
    f = ident.fit_consistent(arm, q, v, a, arm.rnea(q, v, a), base=arm_base, prior=prior, progress=seen.append)
    assert seen[-1] == 1.0 and all(0 <= x <= 1 for x in seen) and len(seen) > 2  # progress=callable(fraction)
    _check_consistent(arm, f)
    assert not f.unconstrained.consistency.ok  # the least-squares completion of this prior is not consistent
    beta = arm_base.of(truth)
    assert np.max(np.abs(f.beta - beta)) < 1e-8 * np.max(np.abs(beta))
    np.testing.assert_allclose(f.beta, arm_base.of(f.pi), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ident.from_log_cholesky(f.theta), f.pi, rtol=0, atol=1e-14)


@pytest.mark.parametrize("sigma,seed", [(0.01, 11), (0.2, 12)])
def test_consistent_fit_of_noisy_torques(arm, arm_base, sigma, seed):
    t, q, v, a = _excitation(arm, n=800)
    truth = arm.inertial_parameters()
    beta = arm_base.of(truth)
    rng = np.random.default_rng(seed)
    prior = truth * (1.0 + 0.3 * rng.uniform(-1, 1, truth.size))
    tau = arm.rnea(q, v, a) + rng.normal(scale=sigma, size=(t.size, arm.nv))
    f = ident.fit_consistent(arm, q, v, a, tau, base=arm_base, prior=prior)
    ls = f.unconstrained
    _check_consistent(arm, f)
    assert not ls.consistency.ok  # what the consistent fit is for
    # within the least-squares confidence: χ² at 99.9 % in the least-squares covariance, every β within
    # 5σ (not in the fit's own covariance: this prior, consistent_prior of a 30 % error, lies 2 to 6
    # of its own standard deviations (geometric distances at w = 1) from the truth, so a posterior
    # covariance is not meant to cover the truth here; tests below check it where the prior is right)
    chi2_999 = __import__("scipy.stats", fromlist=["chi2"]).chi2.ppf(0.999, arm_base.rank)
    d = f.beta - beta
    assert float(d @ np.linalg.solve(ls.covariance, d)) < chi2_999
    assert np.all(np.abs(d) <= ls.confidence(5.0))
    # the fit's own covariance: the data's information plus the prior's, never above the least squares'
    assert np.all(f.std <= ls.std * (1 + 1e-9)) and np.min(f.std / ls.std) < 0.9
    assert f.pi_covariance.shape == (70, 70) and np.all(np.linalg.eigvalsh(f.pi_covariance) > 0)
    # its torque residual is no more than 3 % above the unconstrained one's
    assert ls.residual_rms <= f.residual_rms < 1.03 * ls.residual_rms
    np.testing.assert_allclose(f.moved_chi2, np.sum((arm_base.regressor(ident.stacked_regressor(arm, q, v, a)) @ (f.beta - ls.beta)) ** 2) / f.sigma ** 2, rtol=1e-9)
    # the consistent π through treedyn's own RNEA equals Y π, and the URDF holds it
    fitted = arm.with_inertial_parameters(f.pi)
    y = ident.stacked_regressor(arm, q, v, a) @ f.pi
    ref = fitted.rnea(q, v, a).reshape(-1)
    assert np.max(np.abs(ref - y)) < 1e-10 * np.max(np.abs(ref))
    back = td.Model.from_urdf(ident.urdf_with_parameters(arm, f.pi), strict=True)
    np.testing.assert_allclose(back.inertial_parameters(), f.pi, rtol=0, atol=1e-12 * np.max(np.abs(f.pi)))


def test_consistent_fit_with_massless_bodies():
    # the MJCF humanoid: a floating torso, and multi-joint bodies that treedyn splits into massless ones
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = td.load("humanoid")
    assert np.sum(model.inertial_parameters()[0::10] <= 0) > 0
    rng = np.random.default_rng(30)
    q = np.array([model.random_configuration(seed=s) for s in range(300)])
    v, a = rng.normal(size=(2, 300, model.nv))
    tau = model.rnea(q, v, a) + rng.normal(scale=0.05, size=(300, model.nv))
    f = ident.fit_consistent(model, q, v, a, tau)
    _check_consistent(model, f)
    assert f.residual_rms < 1.03 * f.unconstrained.residual_rms


def test_consistent_fit_errors(arm, arm_base):
    t, q, v, a = _excitation(arm, n=50)
    tau = arm.rnea(q, v, a)
    with pytest.raises(ValueError, match="prior_weight"):
        ident.fit_consistent(arm, q, v, a, tau, base=arm_base, prior_weight=0.0)
    with pytest.raises(ValueError, match="'tau'"):
        ident.fit_consistent(arm, q, v, a, tau[:, :3], base=arm_base)
    with pytest.raises(ValueError, match="did not converge"):
        ident.fit_consistent(arm, q, v, a, tau, base=arm_base, max_evaluations=2)


def test_cli_identify_fit_choice_and_errors(tmp_path, arm):
    # noisy torques of the example's excitation: the least-squares parameters are not consistent there
    t = np.linspace(0.0, 20.0, 2001)
    q, v, a = ident.fourier_excitation(arm, t, harmonics=5, base_frequency=0.1, amplitude=1.0, seed=0)
    tau = arm.rnea(q, v, a) + np.random.default_rng(0).normal(scale=0.05, size=q.shape)
    data = tmp_path / "run.npz"
    np.savez(data, t=t, q=q, v=v, a=a, tau=tau)
    cmd = [sys.executable, "-m", "treedyn.cli", "identify", "arm7", str(data), "--no-progress"]
    out_npz, out_urdf = tmp_path / "ls.npz", tmp_path / "ls.urdf"
    r = subprocess.run(cmd + ["--fit", "least-squares", "--out", str(out_npz), "--urdf", str(out_urdf)],
                       capture_output=True, text=True, timeout=300)
    # the parameters are written, no URDF (none can hold them), exit 1 (not bad input), the reason named
    assert r.returncode == 1, r.stderr + r.stdout
    assert "no URDF written" in r.stderr and "not physically consistent" in r.stderr and "body 'link" in r.stderr
    assert out_npz.exists() and not out_urdf.exists()
    res = np.load(out_npz)
    assert str(res["fit"]) == "least-squares" and not bool(res["consistent"]) and "pi_least_squares" not in res
    # the default (consistent) fit of the same data writes a URDF that loads strictly
    r = subprocess.run(cmd + ["--out", str(tmp_path / "c.npz"), "--urdf", str(tmp_path / "c.urdf")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr + r.stdout
    assert "(whose parameters are not physically consistent)" in r.stdout
    back = td.Model.from_urdf(str(tmp_path / "c.urdf"), strict=True)
    assert ident.physical_consistency(back, back.inertial_parameters()).ok
    # bad input: exit 2 and the problem named
    r = subprocess.run(cmd + ["--prior-weight", "0"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "--prior-weight" in r.stderr
    mj = tmp_path / "one.xml"
    mj.write_text('<mujoco><worldbody><body><joint type="hinge"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
                  '</body></worldbody></mujoco>')
    r = subprocess.run([sys.executable, "-m", "treedyn.cli", "identify", str(mj), str(data)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "not read from URDF" in r.stderr and "--no-urdf" in r.stderr


# --- the consistent fit's covariance (ConsistentFit.covariance, .pi_covariance) ----------------


def _arm3_urdf() -> str:
    def link(name, m, c, i):
        return (f'<link name="{name}"><inertial><origin xyz="{c[0]} {c[1]} {c[2]}" rpy="0 0 0"/><mass value="{m}"/>'
                f'<inertia ixx="{i[0]}" ixy="0" ixz="0" iyy="{i[1]}" iyz="0" izz="{i[2]}"/></inertial></link>')

    def joint(name, parent, child, xyz, axis):
        return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
                '<limit lower="-2.5" upper="2.5" effort="100" velocity="10"/></joint>')

    return ('<robot name="arm3"><link name="base"/>' + link("l1", 2.0, (0, 0, 0.15), (0.02, 0.025, 0.01))
            + link("l2", 1.5, (0.2, 0, 0.01), (0.004, 0.03, 0.028)) + link("l3", 0.6, (0.12, 0.01, 0), (0.002, 0.008, 0.007))
            + joint("j1", "base", "l1", "0 0 0.1", "0 0 1") + joint("j2", "l1", "l2", "0 0 0.3", "0 1 0")
            + joint("j3", "l2", "l3", "0.4 0 0", "0 1 0") + "</robot>")


@pytest.fixture(scope="module")
def arm3():
    """A 3-body spatial arm (yaw, pitch, pitch; 15 base parameters) and one excitation of it (400
    samples over 10 s): (model, base, q, v, a, tau without noise)."""
    model = td.Model.from_urdf(_arm3_urdf())
    base = ident.base_parameters(model, seed=1)
    t = np.linspace(0.0, 10.0, 400)
    q, v, a = ident.fourier_excitation(model, t, seed=3, amplitude=1.2, base_frequency=0.2)
    return model, base, q, v, a, model.rnea(q, v, a)


def _prior_draw(rng, pi, w):
    """A prior drawn about π as the prior term weighs it: per body J₀ = L e^X Lᵀ (J = L Lᵀ), X
    symmetric with N(0, 1/w) on the diagonal and N(0, 1/(2w)) off it, so that the prior rows at the
    truth, √w ‖log(J₀^{-½} J J₀^{-½})‖ entrywise, are standard normal."""
    j = ident.pseudo_inertia(pi)
    lo = np.linalg.cholesky(j)
    g = rng.normal(size=j.shape) / np.sqrt(2.0 * w)
    x = (g + np.swapaxes(g, 1, 2)) / np.sqrt(2.0)
    lam, vec = np.linalg.eigh(x)
    e = (vec * np.exp(lam)[:, None, :]) @ np.swapaxes(vec, 1, 2)
    return ident.parameters_from_pseudo_inertia(lo @ e @ np.swapaxes(lo, 1, 2))


def test_consistent_covariance_monte_carlo(arm3):
    # K fits of the same excitation, each with its own torque noise and its own prior drawn about the
    # truth as the prior says (w = 100: 10 % on each entry of the log), so that the posterior
    # covariance is the covariance of the error β − β_true (over one fixed prior it would not be:
    # the spread about a biased mean is smaller). σ = 0.05 N·m makes the data decide some base
    # parameters (std ratio to the least squares' about 0.9-1) and the prior others (0.09-0.5).
    model, base, q, v, a, tau0 = arm3
    truth = model.inertial_parameters()
    beta = base.of(truth)
    w, sigma, k_draws = 100.0, 0.05, 300
    rng = np.random.default_rng(40)
    z, z_ls, chi2 = [], [], []
    for _ in range(k_draws):
        prior = _prior_draw(rng, truth, w)
        tau = tau0 + rng.normal(scale=sigma, size=tau0.shape)
        f = ident.fit_consistent(model, q, v, a, tau, base=base, prior=prior, prior_weight=w)
        d = f.beta - beta
        z.append(d / f.std)
        z_ls.append(d / f.unconstrained.std)
        chi2.append(float(d @ np.linalg.solve(f.covariance, d)))
    z, z_ls = np.array(z), np.array(z_ls)
    r = base.rank
    # per base parameter, the empirical RMS of the error over the predicted std: the RMS of K = 300
    # standard normals is 1 ± 1/√(2K) = ± 0.041; the band ± 0.15 is 3.7 of those (15 parameters:
    # a chance failure of one ~ 3e-3), with room for the linearisation's few %
    ratio = np.sqrt(np.mean(z ** 2, axis=0))
    assert np.all(np.abs(ratio - 1.0) < 0.15), ratio
    # the least-squares std would fail it: the prior pins several base parameters
    assert np.sum(np.abs(np.sqrt(np.mean(z_ls ** 2, axis=0)) - 1.0) >= 0.15) >= 5
    # ±2σ intervals: 95.45 %; per parameter (binomial std over 300 draws 1.2 %) at least 90 %, pooled
    # over the 15 (4500, correlated within a draw) within 2 % (the least squares' would give ~99 %)
    inside = np.abs(z) < 2.0
    assert np.all(inside.mean(axis=0) >= 0.90), inside.mean(axis=0)
    assert abs(inside.mean() - 0.9545) < 0.02, inside.mean()
    # the whole matrix, correlations included: E[dᵀ Σ⁻¹ d] = r; the mean of K χ²_r is r ± √(2r/K) = ± 0.32
    assert abs(np.mean(chi2) - r) < 1.5, np.mean(chi2)


def test_consistent_covariance_is_the_least_squares_one_under_a_weak_prior(arm3):
    # low noise (σ = 2 mN·m) and a consistent prior (each body scaled by 0.8-1.2): the least-squares
    # β̂ is reached by consistent bodies (β = β̂ to 1e-3 of its std) well inside the consistent set
    # (the least-squares completion need not be consistent: its unseen part is the prior's). Then Σ⁻¹ = A + P_β with A the
    # least-squares information and P_β, the prior's information on β, proportional to w: the
    # eigenvalues of Σ in the least-squares metric lie in [1 − c w, 1], c ~ 1e-2 here
    model, base, q, v, a, tau0 = arm3
    rng = np.random.default_rng(41)
    truth = model.inertial_parameters()
    prior = truth * np.repeat(rng.uniform(0.8, 1.2, model.n_bodies - 1), 10)
    tau = tau0 + rng.normal(scale=0.002, size=tau0.shape)
    dev = {}
    for w in (1e-2, 1e-4):
        f = ident.fit_consistent(model, q, v, a, tau, base=base, prior=prior, prior_weight=w)
        ls = f.unconstrained
        assert f.moved_std < 1e-3
        assert np.all(np.linalg.eigvalsh(ident.pseudo_inertia(f.pi))[:, 0] > 0.05 * np.linalg.eigvalsh(ident.pseudo_inertia(truth))[:, 0])
        li = np.linalg.inv(np.linalg.cholesky(ls.covariance))
        e = np.linalg.eigvalsh(li @ f.covariance @ li.T)
        assert e[-1] < 1.0 + 1e-9  # never above the least squares'
        dev[w] = 1.0 - e[0]
    # equal to 1e-5 (relative, every direction) at w = 1e-4, and the deviation is the prior's: linear in w
    assert 0 < dev[1e-4] < 1e-5, dev
    assert 50 < dev[1e-2] / dev[1e-4] < 200, dev


def test_consistent_covariance_is_the_gauss_newton_one(arm3):
    # at w = 1 (where JᵀJ, condition ~1e10, can still be inverted directly to ~1e-6): the covariances
    # against B D (JᵀJ)⁻¹ Dᵀ Bᵀ and D (JᵀJ)⁻¹ Dᵀ, with J from _objective at θ* and D = ∂π/∂θ by
    # central differences of from_log_cholesky at θ*
    model, base, q, v, a, tau0 = arm3
    rng = np.random.default_rng(42)
    truth = model.inertial_parameters()
    tau = tau0 + rng.normal(scale=0.05, size=tau0.shape)
    f = ident.fit_consistent(model, q, v, a, tau, base=base, prior=_prior_draw(rng, truth, 1.0), prior_weight=1.0)
    w = ident.stacked_regressor(model, q, v, a)
    qw, rw = np.linalg.qr(w)
    l0inv = np.linalg.inv(np.linalg.cholesky(ident.pseudo_inertia(f.prior)))
    x = f.theta.reshape(-1)
    _, jac = ident._objective(x, rw, qw.T @ (tau - model.armature * a).reshape(-1), f.sigma, l0inv, 1.0)
    h = 1e-6
    d = np.zeros((30, 30))
    for k in range(30):
        e = np.zeros(30)
        e[k] = h
        d[:, k] = (ident.from_log_cholesky((x + e).reshape(3, 10)) - ident.from_log_cholesky((x - e).reshape(3, 10))) / (2 * h)
    _, dpi = ident.from_log_cholesky(f.theta, jacobian=True)
    for b in range(3):
        blk = d[10 * b: 10 * b + 10, 10 * b: 10 * b + 10]
        assert np.max(np.abs(blk - dpi[b])) < 1e-7 * np.max(np.abs(dpi[b]))
    cov_pi = d @ np.linalg.inv(jac.T @ jac) @ d.T
    cov = base.matrix @ cov_pi @ base.matrix.T
    li = np.linalg.inv(np.linalg.cholesky(cov))
    e = np.linalg.eigvalsh(li @ f.covariance @ li.T)
    assert np.all(np.abs(e - 1.0) < 1e-4), e
    assert np.max(np.abs(f.pi_covariance - cov_pi)) < 1e-6 * np.max(np.abs(cov_pi))
    np.testing.assert_allclose(f.std, np.sqrt(np.diag(f.covariance)), rtol=1e-14)
    assert np.min(f.std / f.unconstrained.std) < 0.7  # a case where the two differ


def test_consistent_covariance_refuses_an_unresolvable_body():
    # the prior rows of body 'b1' made singular to rounding: an error naming it, not a zero variance
    n, nb = 20, 2
    rng = np.random.default_rng(43)
    jac = np.zeros((2 * n, n))
    jac[:n] = rng.normal(size=(n, n))
    for b in range(nb):
        jac[n + 10 * b: n + 10 * b + 10, 10 * b: 10 * b + 10] = np.eye(10) + 0.1 * rng.normal(size=(10, 10))
    jac[n + 10 + 9, 10:20] = jac[n + 10 + 8, 10:20] * (1 + 1e-15)
    dpi = np.broadcast_to(np.eye(10), (nb, 10, 10))
    bm = np.eye(n)
    with pytest.raises(ValueError, match="body 'b1'.*condition number.*double precision"):
        ident._posterior_covariance(jac, dpi, bm, rng.normal(size=(40, n)), 1.0, ["b0", "b1"])
    # resolvable: the covariance of π is (JᵀJ)⁻¹ (D = 1) and of β = π the same
    jac[n + 10 + 9, 10:20] = rng.normal(size=10)
    wb = rng.normal(size=(40, n))
    jac[:n] = np.linalg.qr(wb)[1]
    cov, cov_pi = ident._posterior_covariance(jac, dpi, bm, wb, 1.0, ["b0", "b1"])
    ref = np.linalg.inv(jac.T @ jac)
    np.testing.assert_allclose(cov_pi, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))
    np.testing.assert_allclose(cov, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))
