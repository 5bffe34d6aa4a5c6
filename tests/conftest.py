import importlib.util
import os
import pathlib
import sysconfig

import pytest

import treedyn as td

MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


@pytest.fixture
def arm():
    return td.Model.from_urdf(str(MODELS / "arm7.urdf"))


@pytest.fixture
def floating_arm():
    return td.Model.from_urdf(str(MODELS / "arm7.urdf"), floating_base=True)


def robots_dir() -> str | None:
    """example-robot-data's ``robots`` folder (cmeel layout): next to the installed Pinocchio or in
    this Python's site-packages; None when it is not installed. (Tests import it: ``from conftest
    import robots_dir``.)"""
    candidates = []
    spec = importlib.util.find_spec("pinocchio")
    if spec is not None and spec.origin:
        d = os.path.dirname(os.path.abspath(spec.origin))
        while True:
            candidates.append(os.path.join(d, "share", "example-robot-data", "robots"))
            candidates.append(os.path.join(d, "cmeel.prefix", "share", "example-robot-data", "robots"))
            parent = os.path.dirname(d)
            if parent == d:
                break
            d = parent
    for key in ("purelib", "platlib"):
        candidates.append(os.path.join(sysconfig.get_paths()[key], "cmeel.prefix", "share", "example-robot-data", "robots"))
    return next((c for c in candidates if os.path.isdir(c)), None)
