"""Progress bars (tqdm) of simulate, rollout and the self-checks, and of the commands simulate,
rollout and check: a bar reaches the run's total, does not change the results, is off when stderr
is not a terminal unless asked (--progress, a tqdm object), and --no-progress turns it off."""

from __future__ import annotations

import io

import numpy as np
import pytest
from tqdm import tqdm

import treedyn as td
from treedyn import _progress
from treedyn.cli import main
from treedyn.selfcheck import run_checks


class Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_simulate_moves_a_given_bar_to_its_total_and_keeps_the_results():
    model = td.load("arm7")
    q0 = model.random_configuration(seed=1)
    out = io.StringIO()
    bar = tqdm(file=out, disable=False, mininterval=0)
    traj = td.simulate(model, q0, t_span=(0, 0.3), dt=1e-3, progress=bar)
    assert bar.total == 300 and bar.n == 300
    assert "300/300" in out.getvalue()
    plain = td.simulate(model, q0, t_span=(0, 0.3), dt=1e-3)
    np.testing.assert_array_equal(traj.q, plain.q)
    np.testing.assert_array_equal(traj.v, plain.v)
    bar.close()


def test_a_bar_shows_on_a_terminal_only(monkeypatch):
    monkeypatch.setattr(_progress, "DELAY", 0.0)
    model = td.load("two_link_planar")
    pipe = io.StringIO()
    monkeypatch.setattr("sys.stderr", pipe)
    td.simulate(model, t_span=(0, 0.05), dt=1e-3, progress=True)
    assert pipe.getvalue() == ""
    tty = Terminal()
    monkeypatch.setattr("sys.stderr", tty)
    td.simulate(model, t_span=(0, 0.05), dt=1e-3, progress=True)
    td.rollout(model, np.tile(model.neutral(), (8, 1)), steps=10, dt=1e-3, chunk=4, progress=True)
    text = tty.getvalue()
    assert "simulating" in text and "step" in text
    assert "rolling out" in text and "run" in text


def test_rollout_and_checks_report_their_units():
    model = td.load("arm7")
    q0 = np.array([model.random_configuration(seed=k) for k in range(12)])
    bar = tqdm(file=io.StringIO(), disable=False)
    td.rollout(model, q0, steps=5, dt=1e-3, chunk=4, progress=bar)
    assert (bar.total, bar.n) == (12, 12)
    seen = []
    checks = run_checks(model, states=3, seed=0, progress=seen.append)
    assert seen == pytest.approx([1 / 3, 2 / 3, 1.0])
    assert all(c.passed for c in checks)
    with pytest.raises(ValueError, match="argument 'progress' must be None, a bool, a tqdm bar or a callable"):
        td.simulate(model, t_span=0.01, progress="yes")


def test_cli_bars(capsys):
    # stderr captured (not a terminal): no bar unless --progress
    assert main(["check", "arm7", "--states", "2"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["check", "arm7", "--states", "2", "--progress"]) == 0
    assert "checking" in capsys.readouterr().err
    assert main(["simulate", "two_link_planar", "--duration", "0.05", "--progress"]) == 0
    assert "simulating" in capsys.readouterr().err
    assert main(["rollout", "two_link_planar", "--n", "4", "--steps", "5", "--progress"]) == 0
    assert "rolling out" in capsys.readouterr().err
    assert main(["rollout", "two_link_planar", "--n", "4", "--steps", "5", "--no-progress"]) == 0
    assert capsys.readouterr().err == ""
    with pytest.raises(SystemExit):
        main(["check", "arm7", "--progress", "--no-progress"])
