"""Self-contained HTML replays of simulated motions.

``write_html(model, traj, "motion.html")`` writes one HTML file that shows the robot moving in
3D with three.js (WebGL: a depth buffer, lights, shadows on a ground grid): every link's URDF
``<visual>`` geometry (boxes, cylinders, spheres and meshes) in its URDF or mesh-file colour
(or an MJCF model's geoms),
posed at each sample of the trajectory, with orbit/pan/zoom, a camera that follows the base of
a moving robot (a toggle), play/pause/speed, a time slider, a stick figure of the kinematic
tree, the centre of mass and, when the trajectory has them, the contact forces and the ground.
three.js r187 (npm ``three@0.187.0``, MIT) is vendored in ``treedyn/vendor/three`` and inlined
into the page, which needs no network.

What is read
------------
URDF ``<visual>``: ``<origin xyz rpy>`` (R = Rz(yaw) Ry(pitch) Rx(roll)); ``<geometry>`` ``box size``,
``cylinder radius length`` (along local z, centred), ``sphere radius``, ``mesh filename [scale]``;
``<material>`` with an inline ``<color rgba>`` or the name of a material defined anywhere in the
file (``<robot>`` level or an earlier visual). A URDF colour wins over the mesh file's own
colours; without either, meshes are grey.

MJCF models: their geoms as the core's MJCF reader keeps them (``Model.visual``, see
:func:`parse_mjcf_visuals`; those of included files and replicates too), in their ``rgba`` or
material colour.

Mesh files are read by trimesh (pycollada for Collada DAE): STL, OBJ (``mtllib`` colours), DAE
(``<unit meter>`` applied, ``<up_axis>`` not, as in Pinocchio and rviz; node transforms applied, material
diffuse colours; textures are not drawn), PLY, OFF, glTF.

Mesh file names: ``package://PKG/rest`` is looked up in ``package_dirs`` (a mapping
``{PKG: folder}``, or a list of folders that hold package folders), then in the folders above the
URDF file (a folder named PKG, ``<dir>/PKG`` or ``<dir>/share/PKG``), then in ``ROS_PACKAGE_PATH``
and ``AMENT_PREFIX_PATH``; ``file://`` is stripped; relative names are relative to the URDF folder
(the current folder for a model without a file). A mesh that cannot be found or read gives a
warning naming the link and the file, and that link is drawn as part of the stick figure instead.

Meshes are embedded at full resolution up to ``max_triangles`` triangles in all (each use of a
mesh counts); above that budget every mesh is reduced in proportion by quadric decimation
(fast-simplification).
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from typing import Iterable, Mapping, Sequence

import numpy as np

# the rotation of a (w, x, y, z) quaternion, MuJoCo's formula (treedyn.interop.mujoco imports no MuJoCo)
from .interop.mujoco import _rotation as _quaternion_matrix

__all__ = [
    "MESH_FORMATS",
    "Mesh",
    "MeshError",
    "Visual",
    "decimate",
    "load_mesh",
    "parse_mjcf_visuals",
    "parse_visuals",
    "resolve_mesh_path",
    "write_html",
]

# the default triangle budget of a replay (all meshes, each use counted), measured in headless
# Chromium on SwiftShader, the slowest WebGL there is (the README has the figures): 500k triangles
# make a 12.6 MB file, 1.3 s a frame there, and keep talos (205k) and tiago (110k) whole
MAX_TRIANGLES = 500_000

DEFAULT_RGBA = (0.7, 0.7, 0.72, 1.0)


class MeshError(Exception):
    """A mesh file that cannot be read."""


@dataclass
class Mesh:
    """A triangle mesh: ``vertices`` (n, 3) float, ``faces`` (m, 3) int, and optional
    ``colors`` (m, 4) per-face RGBA (from the mesh file's materials; NaN rows where none)."""

    vertices: np.ndarray
    faces: np.ndarray
    colors: np.ndarray | None = None

    @property
    def n_triangles(self) -> int:
        return int(len(self.faces))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        if len(self.vertices) == 0:
            return np.zeros(3), np.zeros(3)
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


@dataclass
class Visual:
    """One URDF ``<visual>`` (or MJCF geom) of ``link``: ``kind`` is ``box``/``cylinder``/``sphere``/``mesh``
    (or ``capsule``, from MJCF: ``radius``, ``length`` between the caps' centres, along z);
    ``origin`` the 4x4 placement in the link frame; ``size`` (box), ``radius``/``length``
    (cylinder, sphere), ``filename``/``scale`` (mesh); ``rgba`` the URDF colour or None."""

    link: str
    kind: str
    origin: np.ndarray
    size: tuple[float, float, float] = (1.0, 1.0, 1.0)
    radius: float = 1.0
    length: float = 1.0
    filename: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    rgba: tuple[float, float, float, float] | None = None
    material: str | None = None


# ----------------------------------------------------------------------------------------------
# URDF


def _floats(text: str | None, n: int | None = None, default=None) -> tuple[float, ...] | None:
    if text is None:
        return default
    vals = tuple(float(x) for x in text.replace(",", " ").split())
    if n is not None and len(vals) != n:
        if n == 3 and len(vals) == 1:  # a scale given as one number
            return (vals[0],) * 3
        raise ValueError(f"expected {n} numbers, got '{text}'")
    return vals


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF rpy: R = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _origin(elem: ET.Element | None) -> np.ndarray:
    m = np.eye(4)
    if elem is None:
        return m
    xyz = _floats(elem.get("xyz"), 3, (0.0, 0.0, 0.0))
    rpy = _floats(elem.get("rpy"), 3, (0.0, 0.0, 0.0))
    m[:3, :3] = rpy_matrix(*rpy)
    m[:3, 3] = xyz
    return m


def _color(mat: ET.Element) -> tuple[float, float, float, float] | None:
    c = mat.find("color")
    if c is None or c.get("rgba") is None:
        return None
    vals = _floats(c.get("rgba"))
    if len(vals) == 3:
        vals = vals + (1.0,)
    if len(vals) != 4:
        return None
    return tuple(float(min(1.0, max(0.0, v))) for v in vals)


def _urdf_root(urdf: str) -> ET.Element:
    text = urdf
    if not text.lstrip().startswith("<"):
        with open(text, encoding="utf-8") as fh:
            text = fh.read()
    root = ET.fromstring(text.encode("utf-8") if isinstance(text, str) else text)
    for el in root.iter():  # drop XML namespaces, if any
        if isinstance(el.tag, str) and "}" in el.tag:
            el.tag = el.tag.split("}", 1)[1]
    return root


def parse_visuals(urdf: str, warnings: list[str] | None = None) -> dict[str, list[Visual]]:
    """The ``<visual>`` elements of every link of a URDF (XML text or file path), in file order:
    ``{link name: [Visual, ...]}``; links without visuals are left out. Problems (an unknown
    geometry, bad numbers) are appended to ``warnings`` and that visual is skipped."""
    warnings = warnings if warnings is not None else []
    root = _urdf_root(urdf)
    materials: dict[str, tuple] = {}
    for mat in root.findall("material"):
        rgba = _color(mat)
        if mat.get("name") and rgba is not None:
            materials[mat.get("name")] = rgba
    for mat in root.iter("material"):  # named colours defined inside visuals are global too
        rgba = _color(mat)
        if mat.get("name") and rgba is not None:
            materials.setdefault(mat.get("name"), rgba)
    out: dict[str, list[Visual]] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        for vis in link.findall("visual"):
            try:
                v = _parse_visual(name, vis, materials)
            except (ValueError, TypeError) as exc:
                warnings.append(f"link '{name}': bad <visual> ({exc}); skipped")
                continue
            if v is None:
                warnings.append(f"link '{name}': <visual> without a known geometry; skipped")
                continue
            out.setdefault(name, []).append(v)
    return out


def _parse_visual(link: str, vis: ET.Element, materials: Mapping[str, tuple]) -> Visual | None:
    origin = _origin(vis.find("origin"))
    rgba = None
    matname = None
    mat = vis.find("material")
    if mat is not None:
        matname = mat.get("name")
        rgba = _color(mat)
        if rgba is None and matname:
            rgba = materials.get(matname)
    geo = vis.find("geometry")
    if geo is None:
        return None
    for g in geo:
        tag = g.tag
        if tag == "box":
            size = _floats(g.get("size"), 3, (1.0, 1.0, 1.0))
            return Visual(link, "box", origin, size=size, rgba=rgba, material=matname)
        if tag == "cylinder":
            return Visual(link, "cylinder", origin, radius=float(g.get("radius", 1)),
                          length=float(g.get("length", 1)), rgba=rgba, material=matname)
        if tag == "sphere":
            return Visual(link, "sphere", origin, radius=float(g.get("radius", 1)), rgba=rgba,
                          material=matname)
        if tag == "mesh":
            fn = g.get("filename") or ""
            scale = _floats(g.get("scale"), 3, (1.0, 1.0, 1.0))
            return Visual(link, "mesh", origin, filename=fn, scale=scale, rgba=rgba,
                          material=matname)
    return None


def _urdf_joints(urdf: str) -> list[tuple[str, str]]:
    root = _urdf_root(urdf)
    edges = []
    for j in root.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None and p.get("link") and c.get("link"):
            edges.append((p.get("link"), c.get("link")))
    return edges


# ----------------------------------------------------------------------------------------------
# MJCF: the core's reader keeps the geoms (Model.visual); this only turns them into Visuals


def _mjcf_visuals(model, warnings: list[str]) -> dict[str, list[Visual]]:
    """``model.visual`` (the core MJCF reader's drawn geoms) as ``{body frame: [Visual, ...]}``;
    the geoms it could not keep (``model.visual_skipped``) are added to ``warnings``."""
    out: dict[str, list[Visual]] = {}
    for g in model.visual:
        local = np.asarray(g["placement"], dtype=np.float64)
        rgba = tuple(float(min(1.0, max(0.0, c))) for c in g["rgba"])
        kind = g["shape"]
        if kind == "sphere":
            v = Visual(g["frame"], "sphere", local, radius=float(g["radius"]), rgba=rgba)
        elif kind in ("capsule", "cylinder"):
            v = Visual(g["frame"], kind, local, radius=float(g["radius"]), length=2.0 * float(g["half_length"]), rgba=rgba)
        elif kind == "box":
            v = Visual(g["frame"], "box", local, size=tuple(2.0 * float(h) for h in g["half"]), rgba=rgba)
        elif kind == "ellipsoid":  # a unit sphere scaled by the semi-axes
            v = Visual(g["frame"], "sphere", local @ np.diag([*map(float, g["radii"]), 1.0]), radius=1.0, rgba=rgba)
        elif kind == "mesh":
            # a file vertex x is drawn at diag(scale) R(refquat)^T (x - refpos) in the geom's frame;
            # the replay draws origin @ diag(scale) @ x, so the reference moves into the origin
            scale = np.asarray(g["scale"], dtype=np.float64)
            refpos = np.asarray(g["refpos"], dtype=np.float64)
            r = _quaternion_matrix(g["refquat"])
            ref = np.eye(4)
            ref[:3, :3] = np.diag(scale) @ r.T @ np.diag(1.0 / scale)
            ref[:3, 3] = -(np.diag(scale) @ r.T @ refpos)
            # (the core's path is absolute)
            v = Visual(g["frame"], "mesh", local @ ref, filename=g["file"], scale=tuple(scale), rgba=rgba)
        else:  # not one the core keeps
            warnings.append(f"body '{g['frame']}': geom '{g['name']}' of shape '{kind}' is not drawn")
            continue
        out.setdefault(g["frame"], []).append(v)
    warnings.extend(model.visual_skipped)
    return out


def parse_mjcf_visuals(xml, path: str | None = None,
                       warnings: list[str] | None = None) -> dict[str, list[Visual]]:
    """The geoms of an MJCF model drawn as MuJoCo's viewer does by default (groups 0-2; planes
    are left to the replay's ground), as the core's MJCF reader keeps them (``Model.visual``:
    ``<include>``, ``<replicate>``, ``<frame>``, default classes, ``fromto``, material colours):
    ``{body frame name: [Visual, ...]}`` with world geoms under ``world`` and unnamed bodies
    named ``body{i}`` by MuJoCo's ids, as treedyn's frames are. ``xml`` is a :class:`treedyn.Model`
    read from MJCF, or MJCF text (``path`` its file, read instead when given, for includes and
    meshes), which is then loaded with ``treedyn.Model.from_mjcf``. Ellipsoids are unit spheres
    scaled by the semi-axes in ``origin``; a mesh's ``refpos``/``refquat`` are folded into
    ``origin``. Geoms the core could not keep are named in ``warnings``."""
    warnings = warnings if warnings is not None else []
    if isinstance(xml, (str, os.PathLike)):
        import warnings as _w

        from . import Model

        with _w.catch_warnings():  # the model's own load warnings are not about its geoms
            _w.simplefilter("ignore")
            model = Model.from_mjcf(path if path is not None else xml)
    else:
        model = xml
    return _mjcf_visuals(model, warnings)


# ----------------------------------------------------------------------------------------------
# file names


def resolve_mesh_path(filename: str, urdf_dir: str | None = None,
                      package_dirs: Mapping[str, str] | Sequence[str] | str | None = None) -> str | None:
    """The file that a URDF mesh ``filename`` names, or None when it cannot be found.

    ``package://PKG/rest``: ``package_dirs[PKG]`` when a mapping; ``DIR/PKG`` (or ``DIR`` itself
    when named PKG, or ``DIR/share/PKG``) for each DIR when a list; then the folders above
    ``urdf_dir``; then ``ROS_PACKAGE_PATH`` / ``AMENT_PREFIX_PATH``. ``file://`` is stripped;
    a relative name is taken relative to ``urdf_dir`` (or the current folder)."""
    fn = filename.strip()
    if fn.startswith("file://"):
        fn = fn[len("file://"):]
    if fn.startswith("package://"):
        rest = fn[len("package://"):]
        pkg, _, sub = rest.partition("/")
        for cand in _package_candidates(pkg, urdf_dir, package_dirs):
            path = os.path.join(cand, sub)
            if os.path.isfile(path):
                return os.path.normpath(path)
        return None
    if fn.startswith("model://"):
        return None
    fn = os.path.expanduser(fn)
    if not os.path.isabs(fn):
        fn = os.path.join(urdf_dir or os.getcwd(), fn)
    return os.path.normpath(fn) if os.path.isfile(fn) else None


def _in_dir(d: str, pkg: str) -> list[str]:
    out = []
    if os.path.basename(os.path.normpath(d)) == pkg:
        out.append(d)
    out.append(os.path.join(d, pkg))
    out.append(os.path.join(d, "share", pkg))
    return [c for c in out if os.path.isdir(c)]


def _package_candidates(pkg, urdf_dir, package_dirs) -> Iterable[str]:
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [os.fspath(package_dirs)]
    if isinstance(package_dirs, Mapping):
        if pkg in package_dirs:
            yield os.fspath(package_dirs[pkg])
    elif package_dirs:
        for d in package_dirs:
            yield from _in_dir(os.fspath(d), pkg)
    if urdf_dir:
        d = os.path.abspath(urdf_dir)
        while True:
            yield from _in_dir(d, pkg)
            up = os.path.dirname(d)
            if up == d:
                break
            d = up
    for var in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        for d in os.environ.get(var, "").split(os.pathsep):
            if d:
                yield from _in_dir(d, pkg)


# ----------------------------------------------------------------------------------------------
# mesh files (read by trimesh; pycollada reads DAE for it)

MESH_FORMATS = (".stl", ".obj", ".dae", ".ply", ".off", ".glb", ".gltf")


def _dae_unit(path: str) -> float:
    """``<unit meter>`` of a Collada file (1 when absent), which trimesh leaves out. Its
    ``<up_axis>`` is not applied: Pinocchio (coal, through assimp), rviz, trimesh and the core's
    collision reader (``io/collada.rs``) all draw a Y_UP or X_UP file in its own axes, and robot
    description files are written for that (example-robot-data's go1 trunk, a Y_UP file, is
    left-right symmetric only so)."""
    unit = 1.0
    try:
        for _, el in ET.iterparse(path, events=("end",)):
            tag = el.tag.rsplit("}", 1)[-1]
            if tag == "unit" and el.get("meter"):
                unit = float(el.get("meter"))
            elif tag == "asset":
                break
    except (ET.ParseError, ValueError) as exc:
        raise MeshError(f"cannot parse '{path}': {exc}") from exc
    return unit


def _dae_without_broken_materials(path: str) -> bytes | None:
    """The Collada file's text without the ``<instance_material>`` bindings to materials that
    pycollada cannot load; None when there are none."""
    import collada
    from collada.common import DaeError

    ok = {m.id for m in collada.Collada(path, ignore=[DaeError]).materials}
    root = ET.parse(path).getroot()
    ns = root.tag[1:].split("}", 1)[0] if root.tag.startswith("{") else ""
    if ns:
        ET.register_namespace("", ns)
    changed = False
    for parent in root.iter():
        for el in list(parent):
            if el.tag.rsplit("}", 1)[-1] == "instance_material" and el.get("target", "").lstrip("#") not in ok:
                parent.remove(el)
                changed = True
    return ET.tostring(root, encoding="utf-8") if changed else None


def _face_colors(geom, n_faces: int, dae: bool) -> np.ndarray | None:
    """(n_faces, 4) RGBA in [0, 1] from a trimesh visual: ColorVisuals' face colours (or the mean
    of their vertex colours), or a material's colour (OBJ ``Kd``/``d``, textured or not; an
    untextured DAE ``<diffuse>``, linear -> sRGB); None when the file gives no colour."""
    vis = getattr(geom, "visual", None)
    if vis is None:
        return None
    if vis.kind == "texture":
        mat = getattr(vis, "material", None)
        if mat is None or not hasattr(mat, "_name") and not dae:
            return None  # OBJ without a material of its own: trimesh's unnamed placeholder
        if dae and (getattr(mat, "image", None) is not None or getattr(mat, "baseColorTexture", None) is not None):
            return None  # DAE textures are not drawn: such parts take the default grey
        col = getattr(mat, "diffuse", None) if not dae else None  # OBJ: the Kd colour, textured or not
        col = col if col is not None else getattr(mat, "main_color", None)
        if col is None:
            return None
        rgba = np.asarray(col, dtype=np.float64)[:4] / 255.0
        if dae:
            rgba[:3] = [_srgb(c) for c in rgba[:3]]
        return np.tile(rgba, (n_faces, 1))
    if not getattr(vis, "defined", True):
        return None
    if vis.kind == "face":
        return np.asarray(vis.face_colors, dtype=np.float64)[:, :4] / 255.0
    if vis.kind == "vertex":
        vc = np.asarray(vis.vertex_colors, dtype=np.float64)[:, :4] / 255.0
        return vc[np.asarray(geom.faces)].mean(axis=1)
    return None


def load_mesh(path: str) -> Mesh:
    """Reads a mesh file with trimesh: STL, OBJ (with its MTL colours), Collada DAE (through
    pycollada; ``<unit meter>`` is applied, ``<up_axis>`` is not, as in Pinocchio and rviz), PLY, OFF, glTF. The
    file's node transforms are applied and all its parts are joined into one Mesh, whose
    ``colors`` (m, 4) hold each face's colour (NaN rows where the file gives none). Raises
    MeshError for a file that is missing, unreadable, of another format or without triangles."""
    ext = os.path.splitext(path)[1].lower()
    if ext not in MESH_FORMATS:
        raise MeshError(f"unsupported mesh format '{ext or path}' ({', '.join(MESH_FORMATS)} are read)")
    if not os.path.isfile(path):
        raise MeshError(f"cannot read '{path}': no such file")
    try:
        import trimesh
    except ImportError as exc:
        raise MeshError(f"reading '{path}' needs trimesh (pip install 'treedyn[viewer]'): {exc}") from exc
    unit = _dae_unit(path) if ext == ".dae" else 1.0
    try:
        scene = trimesh.load_scene(path, file_type=ext[1:], process=False)
        parts = scene.dump(concatenate=False)
        if ext == ".dae" and not parts:
            # pycollada drops a node whose <bind_material> names a material it could not load
            # (a missing texture, say): load again without those bindings (those parts are grey)
            fixed = _dae_without_broken_materials(path)
            if fixed is not None:
                scene = trimesh.load_scene(io.BytesIO(fixed), file_type="dae", process=False)
                parts = scene.dump(concatenate=False)
    except Exception as exc:  # malformed files: any parse failure is a MeshError
        raise MeshError(f"cannot parse '{path}': {type(exc).__name__}: {exc}") from exc
    vs, fs, cs = [], [], []
    base = 0
    any_color = False
    for g in parts:
        if not isinstance(g, trimesh.Trimesh) or len(g.faces) == 0:
            continue
        v = np.asarray(g.vertices, dtype=np.float64)
        f = np.asarray(g.faces, dtype=np.int64)
        col = _face_colors(g, len(f), ext == ".dae")
        any_color |= col is not None
        vs.append(v)
        fs.append(f + base)
        cs.append(col if col is not None else np.full((len(f), 4), math.nan))
        base += len(v)
    if not fs:
        raise MeshError(f"'{path}' has no triangles")
    v = np.concatenate(vs) * unit
    f = np.concatenate(fs)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"'{path}' has faces that index missing vertices")
    if not np.all(np.isfinite(v)):
        raise MeshError(f"'{path}' has non-finite vertices")
    mesh = _compact(Mesh(v, f, np.concatenate(cs) if any_color else None))
    if mesh.n_triangles == 0:
        raise MeshError(f"'{path}' has no triangles")
    return mesh


def _srgb(c: float) -> float:
    """Linear -> sRGB: DAE exporters (Blender, ...) write linear colours."""
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def _compact(mesh: Mesh) -> Mesh:
    """Welds equal vertices (as float32) and drops unused ones and degenerate faces."""
    v32 = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    uniq, inv = np.unique(v32, axis=0, return_inverse=True)
    f = inv.reshape(-1)[mesh.faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    colors = mesh.colors[keep] if mesh.colors is not None else None
    used = np.unique(f)
    remap = np.full(len(uniq), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Mesh(uniq[used].astype(np.float64), remap[f], colors)


# ----------------------------------------------------------------------------------------------
# decimation


def decimate(mesh: Mesh, target: int) -> Mesh:
    """A mesh of at most ``target`` triangles (at least 4) by quadric edge collapse
    (fast-simplification); ``mesh`` itself when it is small enough already. Per-face colours are
    kept when they are all the same (write_html decimates each colour's part on its own) and
    dropped otherwise."""
    target = max(int(target), 4)
    if mesh.n_triangles <= target:
        return mesh
    try:
        import fast_simplification
    except ImportError as exc:
        raise MeshError(f"decimating a mesh needs fast-simplification (pip install 'treedyn[viewer]'): {exc}") from exc
    v = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int32)
    goal = target
    out_v, out_f = v, f
    for _ in range(6):  # the collapse can stop above its goal: ask for less until it fits
        out_v, out_f = fast_simplification.simplify(v, f, target_count=min(goal, len(f) - 1))
        if len(out_f) <= target:
            break
        goal = max(1, int(goal * 0.8 * target / len(out_f)))
    out_f = np.asarray(out_f, dtype=np.int64)[:target]
    colors = None
    if mesh.colors is not None:
        c = np.nan_to_num(mesh.colors, nan=-1.0)
        if np.all(c == c[0]):
            colors = np.tile(mesh.colors[0], (len(out_f), 1))
    return _compact(Mesh(np.asarray(out_v, dtype=np.float64), out_f, colors))


def _closed_and_oriented(f: np.ndarray) -> bool:
    """Whether nearly every directed edge has its reverse (a closed, consistently wound mesh,
    whose back faces may be culled)."""
    if len(f) == 0:
        return False
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(e.max()) + 1
    fwd = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    return float(np.isin(rev, fwd).mean()) > 0.98


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# ----------------------------------------------------------------------------------------------
# the page


def _b64(arr: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(arr).tobytes()).decode("ascii")


def _select_samples(t: np.ndarray, max_fps: float | None) -> np.ndarray:
    n = len(t)
    if n <= 1 or not max_fps or max_fps <= 0:
        return np.arange(n)
    dur = float(t[-1] - t[0])
    k = np.arange(int(math.floor(dur * max_fps + 1e-9)) + 1)
    targets = t[0] + k / float(max_fps)
    i = np.clip(np.searchsorted(t, targets), 1, n - 1)
    left = t[i - 1]
    right = t[i]
    i = np.where(np.abs(targets - left) <= np.abs(right - targets), i - 1, i)
    return np.unique(i)


def _ground_height(ground) -> float | None:
    """The height of a trajectory's ``ground`` (an object with ``height``, a mapping with
    "height", or a sequence (height, friction, restitution)); None without one."""
    if ground is None:
        return None
    if hasattr(ground, "height"):
        h = ground.height
    elif isinstance(ground, Mapping):
        h = ground.get("height")
    else:
        arr = np.asarray(ground, dtype=np.float64).reshape(-1)
        h = arr[0] if arr.size else None
    if h is None or not np.isfinite(float(h)):
        raise ValueError(f"traj.ground must give a finite height, got {ground!r}")
    return float(h)


def _contacts(traj, n: int, sel: np.ndarray):
    """``(points, forces)`` (len(sel), n_c, 3) of a trajectory with ``contact_points`` and
    ``contact_forces`` (samples, n_c, 3), world frame; None without them."""
    pts = getattr(traj, "contact_points", None)
    frc = getattr(traj, "contact_forces", None)
    if pts is None and frc is None:
        return None
    if pts is None or frc is None:
        raise ValueError("traj has only one of contact_points and contact_forces; both are needed")
    pts = np.asarray(pts, dtype=np.float64)
    frc = np.asarray(frc, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[0] != n or pts.shape[2] != 3 or frc.shape != pts.shape:
        raise ValueError(f"traj.contact_points and traj.contact_forces must both have shape ({n}, n_c, 3), "
                         f"got {pts.shape} and {frc.shape}")
    return pts[sel], frc[sel]


@dataclass
class _Piece:
    """One geometry of the page: a mesh in one colour (or a whole mesh under a URDF colour)."""

    mesh: Mesh
    uses: int = 0


def write_html(model, traj, path, *, title: str | None = None, max_fps: float = 60,
               package_dirs: Mapping[str, str] | Sequence[str] | str | None = None,
               max_triangles: int = MAX_TRIANGLES) -> list[str]:
    """Writes a self-contained HTML replay of ``traj`` for ``model`` to ``path``; returns the
    warnings (meshes that could not be loaded or were decimated, ...).

    ``traj.t`` (n,) and ``traj.q`` (n, nq) are required; optional, read when present:
    ``traj.contact_points`` and ``traj.contact_forces`` (n, n_c, 3, world frame; drawn as arrows
    at the points; NaN points or zero forces are not drawn) and ``traj.ground`` (its height,
    first of (height, friction, restitution), sets the ground plane). The centre of mass is
    drawn from ``model.center_of_mass`` at each embedded sample. At most ``max_fps`` samples per
    second of simulated time are embedded (the samples nearest to a 1/max_fps grid); meshes are
    drawn at full resolution up to ``max_triangles`` triangles in all, and decimated to fit above."""
    warnings: list[str] = []
    t = np.asarray(traj.t, dtype=np.float64).reshape(-1)
    q = np.asarray(traj.q, dtype=np.float64)
    if q.ndim == 1 and model.nq == 1:
        q = q.reshape(-1, 1)
    if q.ndim != 2 or q.shape[1] != model.nq:
        raise ValueError(f"traj.q must have shape (n, {model.nq}), got {q.shape}")
    if len(t) != len(q) or len(t) == 0:
        raise ValueError(f"traj.t ({len(t)}) and traj.q ({len(q)}) must have the same, non-zero length")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("traj.t must be finite and non-decreasing")
    if not np.all(np.isfinite(q)):
        raise ValueError("traj.q has non-finite values")
    if int(max_triangles) < 1:
        raise ValueError(f"max_triangles must be positive, got {max_triangles}")

    sel = _select_samples(t, max_fps)
    times = t[sel]
    contacts = _contacts(traj, len(t), sel)
    ground_h = _ground_height(getattr(traj, "ground", None))
    frames = np.stack([np.asarray(model.frame_placements(q[i]), dtype=np.float64) for i in sel])
    com = np.stack([np.asarray(model.center_of_mass(q[i]), dtype=np.float64) for i in sel])
    frame_names = list(model.frame_names)
    fidx = {n: i for i, n in enumerate(frame_names)}

    xml, urdf_path = model.urdf_xml, model.urdf_path
    urdf_dir = os.path.dirname(os.path.abspath(urdf_path)) if urdf_path else None
    visuals: dict[str, list[Visual]] = {}
    joints: list[tuple[str, str]] = []
    if xml is not None:
        visuals = parse_visuals(xml, warnings)
        joints = _urdf_joints(xml)
    elif getattr(model, "source_format", None) == "mjcf":
        visuals = _mjcf_visuals(model, warnings)
    else:
        warnings.append("the model carries no URDF or MJCF text: only the stick figure is drawn")

    # parts: primitives as three.js geometries scaled by their matrix; meshes as pieces
    pieces: list[_Piece] = []
    mesh_pieces: dict[tuple[str, bool], list[tuple[int, tuple | None]]] = {}
    mesh_failed: set[str] = set()
    loaded: dict[str, Mesh] = {}
    fallback: set[int] = set()
    parts: list[dict] = []
    for link, vis_list in visuals.items():
        if link not in fidx:
            warnings.append(f"link '{link}' is not a frame of the model; its visuals are skipped")
            continue
        li = fidx[link]
        for vis in vis_list:
            local = vis.origin.copy()
            if vis.kind == "box":
                parts.append({"frame": li, "kind": "box", "m": local @ np.diag(list(vis.size) + [1.0]),
                              "rgba": vis.rgba or DEFAULT_RGBA})
                continue
            if vis.kind == "cylinder":
                parts.append({"frame": li, "kind": "cylinder", "rgba": vis.rgba or DEFAULT_RGBA,
                              "m": local @ np.diag([vis.radius, vis.radius, vis.length, 1.0])})
                continue
            if vis.kind == "sphere":
                parts.append({"frame": li, "kind": "sphere", "rgba": vis.rgba or DEFAULT_RGBA,
                              "m": local @ np.diag([vis.radius] * 3 + [1.0])})
                continue
            if vis.kind == "capsule":  # along local z, centred; length between the caps' centres
                parts.append({"frame": li, "kind": "capsule", "rgba": vis.rgba or DEFAULT_RGBA, "m": local,
                              "radius": float(vis.radius), "length": float(vis.length)})
                continue
            resolved = resolve_mesh_path(vis.filename, urdf_dir, package_dirs)
            if resolved is None:
                warnings.append(f"link '{link}': mesh '{vis.filename}' not found; drawn as a stick figure")
                fallback.add(li)
                continue
            if resolved in mesh_failed:
                warnings.append(f"link '{link}': mesh '{vis.filename}' could not be read; drawn as a stick figure")
                fallback.add(li)
                continue
            if resolved not in loaded:
                try:
                    loaded[resolved] = load_mesh(resolved)
                except MeshError as exc:
                    warnings.append(f"link '{link}': mesh '{vis.filename}' could not be read ({exc}); "
                                    "drawn as a stick figure")
                    fallback.add(li)
                    mesh_failed.add(resolved)
                    continue
            key = (resolved, vis.rgba is None)
            if key not in mesh_pieces:
                m = loaded[resolved]
                if vis.rgba is None and m.colors is not None:  # the file's colours: one piece each
                    cols = np.nan_to_num(m.colors, nan=-1.0)
                    uniq, inv = np.unique(cols, axis=0, return_inverse=True)
                    inv = inv.reshape(-1)
                    lst = []
                    for k, c in enumerate(uniq):
                        sub = _compact(Mesh(m.vertices, m.faces[inv == k]))
                        if sub.n_triangles:
                            pieces.append(_Piece(sub))
                            lst.append((len(pieces) - 1, None if c[0] < 0 else tuple(float(x) for x in c)))
                else:
                    pieces.append(_Piece(Mesh(m.vertices, m.faces)))
                    lst = [(len(pieces) - 1, None)]
                mesh_pieces[key] = lst
            scale = local @ np.diag(list(vis.scale) + [1.0])
            for pi, rgba in mesh_pieces[key]:
                pieces[pi].uses += 1
                parts.append({"frame": li, "kind": "mesh", "piece": pi, "m": scale,
                              "rgba": vis.rgba or rgba or DEFAULT_RGBA})

    # triangle budget: full resolution while it fits, else every piece reduced in proportion
    before = sum(p.mesh.n_triangles * p.uses for p in pieces)
    if before > max_triangles:
        orig = [p.mesh for p in pieces]
        scale = max_triangles / before
        for _ in range(4):
            for p, m in zip(pieces, orig):
                p.mesh = decimate(m, int(m.n_triangles * scale))
            got = sum(p.mesh.n_triangles * p.uses for p in pieces)
            if got <= max_triangles:
                break
            scale *= 0.95 * max_triangles / got
        after = sum(p.mesh.n_triangles * p.uses for p in pieces)
        warnings.append(f"meshes decimated from {before} to {after} triangles (max_triangles={max_triangles})")

    geoms_out = []
    for p in pieces:
        m = p.mesh
        closed = _closed_and_oriented(m.faces)
        f = m.faces
        if closed and _signed_volume(m.vertices, f) < 0:
            f = f[:, ::-1]
        v = m.vertices.astype("<f4")
        u32 = len(v) >= 65536
        geoms_out.append({"v": _b64(v), "i": _b64(f.astype("<u4" if u32 else "<u2")), "u32": bool(u32),
                          "closed": bool(closed), "lo": m.vertices.min(axis=0).tolist(),
                          "hi": m.vertices.max(axis=0).tolist(), "triangles": int(len(f))})

    vis_frames = sorted({p["frame"] for p in parts} | fallback)
    link_slot = {fi: k for k, fi in enumerate(vis_frames)}
    parts_out = []
    for p in parts:
        out = {"link": link_slot[p["frame"]], "kind": p["kind"],
               "m": [round(float(x), 9) for x in p["m"][:3, :].reshape(-1)],
               "rgba": [round(float(c), 4) for c in p["rgba"]]}
        if p["kind"] == "mesh":
            out["geom"] = p["piece"]
        if p["kind"] == "capsule":
            out["radius"], out["length"] = p["radius"], p["length"]
        parts_out.append(out)

    # link placements: rotation (row-major) + translation, float32
    nf = len(times)
    poses = np.zeros((nf, len(vis_frames), 12), dtype="<f4")
    for k, fi in enumerate(vis_frames):
        poses[:, k, :9] = frames[:, fi, :3, :3].reshape(nf, 9)
        poses[:, k, 9:] = frames[:, fi, :3, 3]

    # stick figure: all frames, edges = URDF joints (else body parents)
    edges: list[list[int]] = []
    bodies = list(model.frame_bodies)
    body_frame: dict[int, int] = {}
    for i, b in enumerate(bodies):
        body_frame.setdefault(b, i)
    if joints:
        for parent, child in joints:
            if parent in fidx and child in fidx:
                edges.append([fidx[parent], fidx[child]])
    else:
        parents = list(model.parents)
        for i, b in enumerate(bodies):
            if body_frame[b] != i:
                edges.append([body_frame[b], i])
            elif b > 0 and parents[b] in body_frame and body_frame[parents[b]] != i:
                edges.append([body_frame[parents[b]], i])
    points = frames[:, :, :3, 3].astype("<f4")

    # the base that the camera follows: the first frame of body 1 (the root link of the tree)
    base = body_frame.get(1)

    # bounding boxes: over the first sample (camera framing) and over the motion (grid, shadows)
    def bbox(samples) -> tuple[np.ndarray, np.ndarray]:
        pts = points[samples].reshape(-1, 3).astype(np.float64)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        for p in parts_out:
            if p["kind"] == "mesh":
                g = geoms_out[p["geom"]]
                glo, ghi = np.array(g["lo"]), np.array(g["hi"])
            elif p["kind"] == "capsule":
                ghi = np.array([p["radius"], p["radius"], p["radius"] + p["length"] / 2])
                glo = -ghi
            else:
                glo, ghi = -np.ones(3) * (0.5 if p["kind"] == "box" else 1.0), np.ones(3)
                if p["kind"] in ("box", "cylinder"):
                    ghi = ghi * 0.5 if p["kind"] == "box" else np.array([1.0, 1.0, 0.5])
                    glo = -ghi
            corners = np.array([[x, y, z] for x in (glo[0], ghi[0]) for y in (glo[1], ghi[1]) for z in (glo[2], ghi[2])])
            mm = np.array(p["m"]).reshape(3, 4)
            c_link = corners @ mm[:, :3].T + mm[:, 3]
            R = poses[samples, p["link"], :9].reshape(-1, 3, 3).astype(np.float64)
            tr = poses[samples, p["link"], 9:].astype(np.float64)
            w = np.einsum("fij,cj->fci", R, c_link) + tr[:, None, :]
            lo = np.minimum(lo, w.reshape(-1, 3).min(axis=0))
            hi = np.maximum(hi, w.reshape(-1, 3).max(axis=0))
        return lo, hi

    lo0, hi0 = bbox(slice(0, 1))
    lo, hi = bbox(slice(None))
    base_travel = 0.0
    if base is not None:
        bp = points[:, base, :].astype(np.float64)
        base_travel = float(np.linalg.norm(bp.max(axis=0) - bp.min(axis=0)))
    size0 = float(np.linalg.norm(hi0 - lo0))

    contacts_out = None
    if contacts is not None:
        cp, cf = contacts
        mags = np.linalg.norm(np.nan_to_num(cf), axis=2)
        fmax = float(mags.max()) if mags.size else 0.0
        contacts_out = {"n": int(cp.shape[1]), "points": _b64(cp.astype("<f4")), "forces": _b64(np.nan_to_num(cf).astype("<f4")),
                        "scale": (0.5 * max(size0, 0.1) / fmax) if fmax > 0 else 0.0}
        finite = cp[np.isfinite(cp).all(axis=2)]
        if len(finite):
            lo, hi = np.minimum(lo, finite.min(axis=0)), np.maximum(hi, finite.max(axis=0))

    name = getattr(model, "name", "") or "robot"
    page_title = title if title is not None else f"{name} — treedyn replay"
    data = {
        "version": 2,
        "title": page_title,
        "model": name,
        "times": [round(float(x), 9) for x in times],
        "links": [{"name": frame_names[fi], "fallback": fi in fallback} for fi in vis_frames],
        "poses": _b64(poses),
        "geoms": geoms_out,
        "parts": parts_out,
        "stick": {"names": frame_names, "points": _b64(points), "edges": edges,
                  "fallback": sorted(fallback)},
        "base": base,
        # a base that travels more than half the robot's size: the camera follows it by default
        "moving": bool(base is not None and base_travel > 0.5 * max(size0, 1e-9)),
        "com": _b64(com.astype("<f4")),
        "contacts": contacts_out,
        "ground": None if ground_h is None else {"height": ground_h},
        "bbox": [float(x) for x in lo] + [float(x) for x in hi],
        "bbox0": [float(x) for x in lo0] + [float(x) for x in hi0],
        "triangles": int(sum(geoms_out[p["geom"]]["triangles"] for p in parts_out if p["kind"] == "mesh")),
        "warnings": warnings,
    }
    pkg = resources.files("treedyn")
    three = pkg.joinpath("vendor", "three", "three.min.js").read_text(encoding="utf-8")
    js = pkg.joinpath("replay_viewer.js").read_text(encoding="utf-8")
    for nm, src in (("vendor/three/three.min.js", three), ("replay_viewer.js", js)):
        if "</script" in src.lower() or "<!--" in src:
            raise RuntimeError(f"{nm} must not contain '</script' or '<!--'")
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False)
    payload = payload.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    doc = _PAGE.format(title=html.escape(page_title), heading=html.escape(page_title),
                       data=payload, three=three, js=js)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(doc)
    return warnings


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>{title}</title>
<style>
html, body {{ margin: 0; height: 100%; font: 13px/1.3 system-ui, sans-serif; background: #f4f5f7; color: #222; }}
body {{ display: flex; flex-direction: column; }}
#bar {{ display: flex; align-items: center; gap: 8px; padding: 6px 10px; background: #fff;
        border-bottom: 1px solid #ddd; flex-wrap: wrap; }}
#bar h1 {{ font-size: 14px; margin: 0 12px 0 0; font-weight: 600; }}
#bar button, #bar select {{ font: inherit; padding: 3px 10px; border: 1px solid #bbb; border-radius: 4px;
               background: #f8f8f8; cursor: pointer; }}
#bar button[aria-pressed="true"] {{ background: #dde7f7; border-color: #7f9fd0; }}
#bar button:disabled {{ opacity: 0.5; cursor: default; }}
#time {{ flex: 1 1 160px; min-width: 100px; }}
#time-label {{ font-variant-numeric: tabular-nums; min-width: 110px; }}
#view {{ position: relative; flex: 1 1 auto; min-height: 200px; }}
#canvas {{ position: absolute; inset: 0; width: 100%; height: 100%; display: block; touch-action: none; }}
#help {{ position: absolute; left: 8px; bottom: 6px; color: #777; font-size: 11px; pointer-events: none; }}
#warnings {{ position: absolute; right: 8px; top: 6px; max-width: 45%; background: #fff8e6;
             border: 1px solid #e6c77a; border-radius: 4px; padding: 2px 8px; font-size: 12px; }}
#warnings ul {{ margin: 4px 0; padding-left: 18px; }}
</style>
</head>
<body>
<div id="bar">
<h1 id="heading">{heading}</h1>
<button id="play" type="button" title="play / pause (space)">Pause</button>
<select id="speed" title="playback speed" aria-label="speed">
<option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option>
<option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option>
</select>
<input id="time" type="range" min="0" max="1" step="any" value="0" aria-label="time">
<span id="time-label">0.000 s</span>
<button id="stick" type="button" aria-pressed="false" title="stick figure of the kinematic tree">Stick figure</button>
<button id="meshes" type="button" aria-pressed="true" title="link geometry">Geometry</button>
<button id="follow" type="button" aria-pressed="false" title="the camera follows the base">Follow</button>
<button id="reset" type="button" title="frame the robot again">Reset view</button>
</div>
<div id="view">
<canvas id="canvas"></canvas>
<div id="help">drag: rotate · right-drag / shift-drag: pan · wheel: zoom</div>
</div>
<script type="application/json" id="treedyn-data">{data}</script>
<script>
{three}
</script>
<script>
{js}
</script>
</body>
</html>
"""
