"""URDFs that other tools read, read by treedyn too: pybullet's own robot files (the `pybullet` wheel's
pybullet_data), each with its quirk. Every fix-up is a warning naming the file and line (and link or
joint); `strict=True` refuses what was fixed up; the dynamics of the loaded model agree with
Pinocchio's on the same file (for files urdfdom refuses, on a copy with the quirk mended by hand)."""

from __future__ import annotations

import os
import re
import warnings

import numpy as np
import pytest

import treedyn as td

pybullet_data = pytest.importorskip("pybullet_data")
pin = pytest.importorskip("pinocchio")
from treedyn.interop.pinocchio import PinocchioMap  # noqa: E402

DATA = pybullet_data.getDataPath()
RTOL = 1e-10


def _path(rel: str) -> str:
    path = os.path.join(DATA, rel)
    assert os.path.exists(path), f"{rel} is not in this pybullet wheel"
    return path


def _load(path_or_xml, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = td.Model.from_urdf(path_or_xml, **kw)
    return model, [str(w.message) for w in caught if issubclass(w.category, UserWarning)]


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _agrees_with_pinocchio(model, pin_model, seed=0):
    """RNEA, CRBA and ABA at seeded random states equal Pinocchio's; M is positive definite."""
    pmap = PinocchioMap(model, pin_model)
    pd = pin_model.createData()
    rng = np.random.default_rng(seed)
    for k in range(3):
        q = model.random_configuration(seed=seed * 10 + k)
        v, a, tau = rng.normal(size=(3, model.nv))
        qp, vp = pmap.q_to_pin(q), pmap.v_to_pin(v)
        assert _rel(model.rnea(q, v, a), pmap.v_from_pin(pin.rnea(pin_model, pd, qp, vp, pmap.v_to_pin(a)))) < RTOL
        M_pin = pin.crba(pin_model, pd, qp)
        M_ref = pmap.matrix_from_pin(np.triu(M_pin) + np.triu(M_pin, 1).T)
        M = model.mass_matrix(q)
        assert _rel(M, M_ref) < RTOL
        assert np.linalg.eigvalsh(M).min() > 0.0
        ref = pmap.v_from_pin(pin.aba(pin_model, pd, qp, vp, pmap.v_to_pin(tau)))
        assert _rel(model.aba(q, v, tau), ref) < 1e-8 * max(1.0, np.linalg.cond(M) * 1e-6)


@pytest.mark.parametrize(
    "rel, links",
    [
        # link2 and link3 break I1 + I2 >= I3 by 0.2 % and less
        ("xarm/xarm6_with_gripper.urdf", {"link2", "link3"}),
        # the four thighs break it by 4 %
        ("mini_cheetah/mini_cheetah.urdf", {"thigh_fr", "thigh_fl", "thigh_hr", "thigh_hl"}),
    ],
)
def test_an_inertia_breaking_the_triangle_inequality_loads_with_a_warning(rel, links):
    path = _path(rel)
    model, messages = _load(path)
    triangle = [m for m in messages if "triangle inequality" in m]
    named = {re.search(r"link '([^']+)'", m).group(1) for m in triangle}
    assert named == links, triangle
    for m in triangle:
        # file, line and link, and what was done
        assert re.match(re.escape(path) + r":\d+: link '", m), m
        assert "loaded as it is" in m and "positive definite" in m, m
    with pytest.raises(td.ModelError, match="violates the triangle inequality"):
        td.Model.from_urdf(path, strict=True)
    # Pinocchio loads the same file; the dynamics agree and M stays positive definite
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _agrees_with_pinocchio(model, pin.buildModelFromUrdf(path))


def test_a_declaration_after_blank_lines_reversed_limits_and_stray_dots():
    """biped2d_pybullet.urdf: three blank lines before <?xml ...?>, lower="1" upper="-1" for its
    unlimited base slides (pybullet's convention), and lower="-1.57." on four joints."""
    path = _path("biped/biped2d_pybullet.urdf")
    model, messages = _load(path)
    assert any(m.startswith(f"{path}:4: the XML declaration comes after blank lines") for m in messages), messages
    reversed_ = [m for m in messages if "is above upper" in m]
    assert {re.search(r"joint '([^']+)'", m).group(1) for m in reversed_} == {"y_to_world", "z_to_y"}
    for name in ("y_to_world", "z_to_y"):
        k = model.q_index(name)
        assert model.lower_position_limit[k] == -np.inf and model.upper_position_limit[k] == np.inf
    dots = [m for m in messages if "a stray '.'" in m]
    assert len(dots) == 4 and all("'-1.57.' read as -1.57" in m for m in dots), dots
    assert len(messages) == 1 + 2 + 4, messages
    k = model.q_index("r_knee")
    assert model.lower_position_limit[k] == -1.57
    with pytest.raises(td.ModelError, match="is above upper"):
        td.Model.from_urdf(path, strict=True)
    # urdfdom refuses '-1.57.' (so Pinocchio refuses the file): compare on a copy mended by hand
    text = open(path).read()
    with pytest.raises(Exception):
        pin.buildModelFromXML(text)
    mended = text.lstrip().replace('"-1.57."', '"-1.57"')
    _agrees_with_pinocchio(model, pin.buildModelFromXML(mended))


def test_blank_lines_or_a_bom_before_the_declaration_keep_line_numbers():
    decl = '<?xml version="1.0"?>\n'
    bad = '<robot name="r"><link name="a"/>\n<joint name="j" type="bogus"/></robot>'
    good = '<robot name="r"><link name="a"/></robot>'
    for lead in ("\n\n", "\ufeff\n\n", " \t\r\n\n"):
        # the declaration is on line 3, the bad joint on line 5, as in the file
        with pytest.raises(td.ModelError, match=re.escape("<string>:5: joint 'j'")):
            td.Model.from_urdf(lead + decl + bad)
        model, messages = _load(lead + decl + good)
        assert messages == ["<string>:3: the XML declaration comes after blank lines, which XML does not allow; "
                            "read as if it came first"], messages
    # a declaration where XML wants it (after a byte-order mark at most) gives no warning
    for lead in ("", "\ufeff"):
        model, messages = _load(lead + decl + good)
        assert messages == [] and model.n_bodies == 1


def test_trailing_nul_bytes_are_dropped_with_a_warning(tmp_path):
    xml = '<robot name="r"><link name="a"/></robot>\n'
    p = tmp_path / "nul.urdf"
    p.write_bytes(xml.encode() + b"\0")
    model, messages = _load(str(p))
    assert messages == [f"{p}: 1 NUL byte(s) at the end of the file ignored"]
    # a NUL inside the document is still an error with its line
    p.write_bytes(b'<robot name="r">\n\0<link name="a"/></robot>')
    with pytest.raises(td.ModelError, match=re.escape(f"{p}:2")):
        td.Model.from_urdf(str(p))


def test_a_nul_terminated_file_with_spherical_joints():
    """humanoid.urdf: pybullet's `type="spherical"` joints, and a NUL byte after </robot>."""
    from treedyn.interop.pinocchio import pinocchio_model_from_urdf

    path = _path("humanoid/humanoid.urdf")
    assert open(path, "rb").read().endswith(b"\0")
    model, messages = _load(path)
    assert messages == [f"{path}: 1 NUL byte(s) at the end of the file ignored"], messages
    assert model.joint_types.count("spherical") == 8 and (model.nq, model.nv) == (36, 28)
    # urdfdom refuses the spherical joints, so Pinocchio's model is built through its model API
    # (from the text without its NUL, which Python's XML parser refuses too)
    _agrees_with_pinocchio(model, pinocchio_model_from_urdf(open(path).read().rstrip("\0")))
