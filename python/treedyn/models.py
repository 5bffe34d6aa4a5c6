"""The URDF models bundled with treedyn (``models/`` in the repository)."""

from __future__ import annotations

import os
from pathlib import Path

from ._core import Model


def _model_dirs() -> list[Path]:
    here = Path(__file__).resolve().parent
    # installed wheel: treedyn/models_data; source checkout (editable install): <repo>/models
    return [here / "models_data", here.parent.parent / "models"]


def bundled_model_names() -> list[str]:
    """Names of the bundled models (file names without ``.urdf``)."""
    names: set[str] = set()
    for d in _model_dirs():
        if d.is_dir():
            names.update(p.stem for p in d.glob("*.urdf"))
    return sorted(names)


def bundled_model_path(name: str) -> Path:
    """Path of the bundled model ``name`` (e.g. ``"arm7"``); raises ``ValueError`` listing the
    available names when there is no such model."""
    stem = name[:-5] if name.endswith(".urdf") else name
    for d in _model_dirs():
        p = d / f"{stem}.urdf"
        if p.is_file():
            return p
    raise ValueError(
        f"no bundled model named '{name}' (bundled: {', '.join(bundled_model_names()) or 'none'})"
    )


def load(model: str | os.PathLike, floating_base: bool = False, gravity=None) -> Model:
    """Loads ``model``: a URDF path, a URDF XML string, or the name of a bundled model."""
    text = os.fspath(model)
    if text.lstrip().startswith("<") or os.path.exists(text):
        return Model.from_urdf(text, floating_base=floating_base, gravity=gravity)
    if os.sep in text or text.endswith(".urdf"):
        # looks like a path: report it as a missing file unless it names a bundled model
        try:
            path = bundled_model_path(Path(text).name)
        except ValueError:
            raise ValueError(
                f"no URDF file '{text}' (and no bundled model of that name: "
                f"{', '.join(bundled_model_names())})"
            ) from None
    else:
        path = bundled_model_path(text)
    return Model.from_urdf(str(path), floating_base=floating_base, gravity=gravity)
