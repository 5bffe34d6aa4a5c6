"""The models bundled with treedyn (``models/`` in the repository, compiled into the core), and
:func:`load`, which reads a URDF or MJCF file, string or bundled model."""

from __future__ import annotations

import os
import re

from ._core import Model, bundled_models

# the root element after an optional BOM, XML declaration, comments and processing instructions
_ROOT = re.compile(r"^\ufeff?\s*(?:(?:<\?.*?\?>|<!--.*?-->)\s*)*<([A-Za-z_][\w.:-]*)", re.S)


def xml_format(text: str) -> str | None:
    """``"mjcf"`` for an XML text whose root element is ``<mujoco>``, ``"urdf"`` for ``<robot>``,
    else None."""
    m = _ROOT.match(text)
    root = m.group(1) if m else None
    return {"mujoco": "mjcf", "robot": "urdf"}.get(root)


def bundled_model_names() -> list[str]:
    """Names of the bundled models (file names without ``.urdf`` or ``.xml``)."""
    return sorted(bundled_models())


def bundled_model_xml(name: str) -> str:
    """Text (URDF or MJCF) of the bundled model ``name`` (e.g. ``"arm7"``); raises ``ValueError``
    listing the available names when there is no such model."""
    stem = name[:-5] if name.endswith(".urdf") else name[:-4] if name.endswith(".xml") else name
    models = bundled_models()
    if stem not in models:
        raise ValueError(f"no bundled model named '{name}' (bundled: {', '.join(sorted(models))})")
    return models[stem]


def _file_format(path: str) -> str:
    if path.lower().endswith(".xml"):
        return "mjcf"
    if path.lower().endswith(".urdf"):
        return "urdf"
    with open(path, "rb") as f:
        head = f.read(4096).decode("utf-8", errors="replace")
    return xml_format(head) or "urdf"


def _from(text: str, fmt: str, floating_base: bool, gravity, what: str, strict: bool, mimic: bool,
          package_dirs=None) -> Model:
    if fmt == "mjcf":
        if floating_base:
            raise ValueError(f"floating_base applies to URDF only: the MJCF {what} declares its own free joints")
        if package_dirs is not None:
            raise ValueError(f"package_dirs applies to URDF only: the MJCF {what} finds its meshes by its <compiler meshdir>")
        model = Model.from_mjcf(text, strict=strict, mimic=mimic)
        return model if gravity is None else model.with_gravity(gravity)
    return Model.from_urdf(text, floating_base=floating_base, gravity=gravity, strict=strict, mimic=mimic,
                           package_dirs=package_dirs)


def load(model: str | os.PathLike, floating_base: bool = False, gravity=None, *, strict: bool = False,
         mimic: bool = False, package_dirs=None) -> Model:
    """Loads ``model``: a URDF or MJCF file path (``.xml`` is MJCF), a URDF or MJCF XML string (told
    apart by the root element, ``<robot>`` or ``<mujoco>``), or the name of a bundled model.
    ``floating_base`` (URDF only) attaches the root link by a free-flyer; ``gravity`` (3,)
    replaces the file's gravity; ``strict`` refuses what the readers otherwise load with a warning;
    ``mimic`` couples the mimic joints (URDF ``<mimic>``, MJCF equality ``joint`` constraints with
    a linear ``polycoef``) to their primaries, leaving only the independent coordinates in q and v;
    ``package_dirs`` (URDF only: folders) is where ``package://`` collision meshes are looked up
    before the folders above the file and ``ROS_PACKAGE_PATH`` (see :meth:`Model.from_urdf` and
    :meth:`Model.from_mjcf`)."""
    text = os.fspath(model)
    if text.lstrip("\ufeff").lstrip().startswith("<"):
        return _from(text, xml_format(text) or "urdf", floating_base, gravity, "string", strict, mimic, package_dirs)
    if os.path.exists(text):
        return _from(text, _file_format(text), floating_base, gravity, f"file '{text}'", strict, mimic, package_dirs)
    if os.sep in text or text.endswith(".urdf") or text.endswith(".xml"):
        kind = "MJCF" if text.endswith(".xml") else "URDF"
        raise ValueError(
            f"no {kind} file '{text}' (bundled models, loadable by name: {', '.join(bundled_model_names())})"
        )
    xml = bundled_model_xml(text)
    return _from(xml, xml_format(xml) or "urdf", floating_base, gravity, f"model '{text}'", strict, mimic, package_dirs)


def _model_from_state(state: dict) -> Model:
    """The model a pickle holds (``Model.__reduce__``'s state): read again from its source text,
    options and files (see ``Model._from_state``)."""
    return Model._from_state(state)
