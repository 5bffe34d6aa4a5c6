"""The malformed-URDF suite (crates/treedyn/tests/malformed/) through the Python API: every error
file raises treedyn.ModelError with its message, every warning file loads with its warnings as
Python warnings, and the clean files load without any. Also: a singular joint-space inertia raises
SingularInertiaError naming the joint, from every forward-dynamics path."""

import pathlib
import re
import time
import warnings

import numpy as np
import pytest

import treedyn as td

SUITE = pathlib.Path(__file__).resolve().parent.parent / "crates" / "treedyn" / "tests" / "malformed"
EXPECT = re.compile(r"^<!--\s*(error|warning|loads|options):\s*(.*?)\s*-->$")


def expectations(path):
    """(kind, fragments, options) from the file's first lines, as crates/treedyn/tests/malformed_check
    reads them: kind is 'error' (fragments of the message), 'warning' (one list of fragments per
    warning) or 'loads'; options are the keyword arguments of from_urdf (floating_base, strict, mimic)."""
    errors, warns, loads, options = [], [], False, {}
    text = path.read_bytes().decode("utf-8", errors="replace").lstrip("\ufeff")
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("<?xml"):
            continue
        m = EXPECT.match(line)
        if not m:
            break
        key, value = m.groups()
        if key == "error":
            errors.append(value)
        elif key == "warning" and value.startswith("accepted because") and warns:
            warns[-1].append(value)
        elif key == "warning":
            warns.append([value])
        elif key == "loads":
            loads = True
        elif key == "options" and value in ("floating_base", "strict", "mimic"):
            options[value] = True
    kinds = [k for k, present in (("error", errors), ("warning", warns), ("loads", loads)) if present]
    assert len(kinds) == 1, f"{path.name}: needs exactly one kind of expectation"
    return kinds[0], (errors or warns), options


CASES = sorted(SUITE.glob("*.urdf"))


def test_the_suite_is_there():
    assert len(CASES) >= 40


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_malformed_file(path):
    kind, fragments, options = expectations(path)
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if kind == "error":
            with pytest.raises(td.ModelError) as exc:
                td.Model.from_urdf(str(path), **options)
            for f in fragments:
                assert f in str(exc.value), f"{str(exc.value)!r} lacks {f!r}"
            assert isinstance(exc.value, ValueError)
        else:
            model = td.Model.from_urdf(path, **options)  # os.PathLike accepted too
            messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
            assert messages == model.warnings
            assert len(messages) == (len(fragments) if kind == "warning" else 0), messages
            unused = list(messages)
            for frags in fragments if kind == "warning" else []:
                match = next((m for m in unused if all(f in m for f in frags)), None)
                assert match is not None, f"no warning contains {frags}: {messages}"
                unused.remove(match)
    assert time.perf_counter() - start < 1.0


def test_errors_from_a_string_name_the_string():
    xml = (SUITE / "limit_not_a_number.urdf").read_text()
    with pytest.raises(td.ModelError, match=re.escape("<string>:6: joint 'knee': limit lower '-90deg' is not a number")):
        td.Model.from_urdf(xml)


def test_warnings_can_be_turned_into_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning, match="mimics joint 'left_finger'"):
            td.Model.from_urdf(str(SUITE / "warn_mimic.urdf"))


MASSLESS_LEAF = """<robot name="leaf">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
  <joint name="wrist" type="continuous"><parent link="arm"/><child link="tip"/><axis xyz="0 1 0"/></joint>
</robot>"""


def test_a_singular_inertia_names_the_joint_on_every_path():
    model = td.Model.from_urdf(MASSLESS_LEAF)
    q, v, tau = np.zeros(2), np.zeros(2), np.zeros(2)
    calls = {
        "aba": lambda: model.aba(q, v, tau),
        "forward_dynamics crba": lambda: model.forward_dynamics(q, v, tau, method="crba"),
        "inverse_mass_matrix": lambda: model.inverse_mass_matrix(q),
        "aba batched": lambda: model.aba(np.zeros((5, 2)), np.zeros((5, 2)), np.zeros((5, 2))),
        "simulate": lambda: td.simulate(model, q, v, t_span=(0.0, 0.01), dt=1e-3),
    }
    for name, call in calls.items():
        with pytest.raises((td.SingularInertiaError, td.SimulationError)) as exc:
            call()
        assert "joint 'wrist'" in str(exc.value), (name, str(exc.value))
        assert "singular" in str(exc.value), (name, str(exc.value))
