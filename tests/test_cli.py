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
