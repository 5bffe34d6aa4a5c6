"""The URDF models bundled with treedyn (``models/`` in the repository, compiled into the core)."""

from __future__ import annotations

import os

from ._core import Model, bundled_models


def bundled_model_names() -> list[str]:
    """Names of the bundled models (file names without ``.urdf``)."""
    return sorted(bundled_models())


def bundled_model_xml(name: str) -> str:
    """URDF text of the bundled model ``name`` (e.g. ``"arm7"``); raises ``ValueError`` listing
    the available names when there is no such model."""
    stem = name[:-5] if name.endswith(".urdf") else name
    models = bundled_models()
    if stem not in models:
        raise ValueError(f"no bundled model named '{name}' (bundled: {', '.join(sorted(models))})")
    return models[stem]


def load(model: str | os.PathLike, floating_base: bool = False, gravity=None, *, strict: bool = False) -> Model:
    """Loads ``model``: a URDF file path, a URDF XML string, or the name of a bundled model;
    ``strict`` as in :meth:`Model.from_urdf`."""
    text = os.fspath(model)
    if text.lstrip().startswith("<") or os.path.exists(text):
        return Model.from_urdf(text, floating_base=floating_base, gravity=gravity, strict=strict)
    if os.sep in text or text.endswith(".urdf"):
        raise ValueError(
            f"no URDF file '{text}' (bundled models, loadable by name: {', '.join(bundled_model_names())})"
        )
    return Model.from_urdf(bundled_model_xml(text), floating_base=floating_base, gravity=gravity, strict=strict)
