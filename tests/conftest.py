import pathlib

import pytest

import treedyn as td

MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


@pytest.fixture
def arm():
    return td.Model.from_urdf(str(MODELS / "arm7.urdf"))


@pytest.fixture
def floating_arm():
    return td.Model.from_urdf(str(MODELS / "arm7.urdf"), floating_base=True)
