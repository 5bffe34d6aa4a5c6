"""Optional extras: a missing package is reported by treedyn._optional.require as an ImportError
naming the extra that installs it, in Python and (one line, exit code 2) in the command line; the
extras of pyproject.toml are the ones the helper names. The packages are hidden by setting their
sys.modules entries to None, which makes any import of them raise ImportError."""

from __future__ import annotations

import pathlib
import re

import numpy as np
import pytest

import treedyn as td
from treedyn._optional import EXTRAS, MissingExtraError, install_hint, require
from treedyn.cli import main

ROOT = pathlib.Path(__file__).resolve().parent.parent


def hide(monkeypatch, *modules: str) -> None:
    for name in modules:
        monkeypatch.setitem(__import__("sys").modules, name, None)


def test_require_returns_the_module_and_names_the_extra_when_missing(monkeypatch):
    assert require("numpy", extra="plot") is np
    hide(monkeypatch, "matplotlib", "matplotlib.pyplot")
    with pytest.raises(MissingExtraError, match=re.escape("pip install 'treedyn[plot]'")) as info:
        require("matplotlib.pyplot", extra="plot", purpose="Trajectory.plot")
    assert isinstance(info.value, ImportError) and info.value.extra == "plot" and info.value.name == "matplotlib"
    assert str(info.value).startswith("Trajectory.plot needs the optional package 'matplotlib', which is not installed")
    with pytest.raises(ValueError, match="unknown extra 'plots'"):
        install_hint("plots")


def test_pyproject_declares_the_extras_the_helper_names():
    tomllib = pytest.importorskip("tomllib")
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]

    def names(reqs):
        return tuple(re.split(r"[<>=!~;\[ ]", r, maxsplit=1)[0] for r in reqs)

    for extra, packages in EXTRAS.items():
        assert names(extras[extra]) == packages, extra
    assert extras["all"] == [f"treedyn[{','.join(EXTRAS)}]"]


def test_plot_without_matplotlib(monkeypatch, tmp_path):
    traj = td.simulate(td.load("two_link_planar"), t_span=(0, 0.01), dt=1e-3)
    hide(monkeypatch, "matplotlib", "matplotlib.pyplot")
    with pytest.raises(MissingExtraError, match=re.escape("Trajectory.plot needs the optional package 'matplotlib'")):
        traj.plot(tmp_path / "run.png")
    assert not (tmp_path / "run.png").exists()


def test_dlqr_without_scipy(monkeypatch):
    hide(monkeypatch, "scipy", "scipy.linalg")
    with pytest.raises(MissingExtraError, match=re.escape("needs the optional package 'scipy'")) as info:
        td.dlqr(np.eye(2), np.eye(2), np.eye(2), np.eye(2))
    assert "pip install 'treedyn[control]'" in str(info.value)
    # the argument checks come first: a wrong shape is still reported as such
    with pytest.raises(ValueError, match=r"argument 'Q' has shape \(3, 3\), expected \(2, 2\)"):
        td.dlqr(np.eye(2), np.eye(2), np.eye(3), np.eye(2))


def test_pinocchio_interop_without_pinocchio(monkeypatch):
    from treedyn.interop.pinocchio import pinocchio_model_from_urdf

    hide(monkeypatch, "pinocchio")
    with pytest.raises(MissingExtraError, match=re.escape("pip install 'treedyn[pinocchio]'")):
        pinocchio_model_from_urdf(str(ROOT / "models" / "arm7.urdf"))


def test_cli_plot_without_matplotlib_prints_one_line(monkeypatch, capsys, tmp_path):
    hide(monkeypatch, "matplotlib", "matplotlib.pyplot")
    png = tmp_path / "run.png"
    rc = main(["simulate", "arm7", "--duration", "0.01", "--plot", str(png), "--no-progress"])
    captured = capsys.readouterr()
    assert rc == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("treedyn simulate: error: --plot needs the optional package 'matplotlib'")
    assert lines[0].endswith("pip install 'treedyn[plot]'")
    assert "Traceback" not in captured.err and captured.out == ""  # refused before simulating
    assert not png.exists()
