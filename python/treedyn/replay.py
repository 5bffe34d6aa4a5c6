"""Self-contained HTML replays of simulated motions.

``write_html(model, traj, "motion.html")`` writes one HTML file that shows the robot moving in
3D: every link's URDF ``<visual>`` geometry (boxes, cylinders, spheres and meshes), posed at each
sample of the trajectory, drawn by a small Canvas 2D renderer (``replay_viewer.js``, inlined into
the page: no WebGL, no network, no third-party code) with an orbit camera, play/pause, a time
slider and a stick-figure overlay of the kinematic tree.

What is read
------------
URDF ``<visual>``: ``<origin xyz rpy>`` (R = Rz(yaw) Ry(pitch) Rx(roll)); ``<geometry>`` ``box size``,
``cylinder radius length`` (along local z, centred), ``sphere radius``, ``mesh filename [scale]``;
``<material>`` with an inline ``<color rgba>`` or the name of a material defined anywhere in the
file (``<robot>`` level or an earlier visual). A URDF colour wins over the mesh file's own
colours; without either, meshes are grey.

Mesh files (by extension, case-insensitive):

- STL, binary and ASCII.
- OBJ: ``v`` and ``f`` (polygons are fan-triangulated; ``i``, ``i/j``, ``i//k``, ``i/j/k`` forms;
  negative indices), ``usemtl`` colours from ``mtllib`` files (``Kd``, ``d``; ``Tr`` ignored).
- Collada DAE, the subset that robot descriptions use: ``<float_array>`` sources with
  ``<accessor stride>``, ``<vertices>``, ``<triangles>``, ``<polylist>`` (``<vcount>``),
  ``<polygons>`` (one ``<p>`` per polygon; holes ``<ph>`` are ignored), ``<trifans>``,
  ``<tristrips>``, any number of ``<input>`` with their offsets (only ``VERTEX`` is used);
  ``<unit meter>`` and ``<up_axis>`` (Y_UP and X_UP are turned to Z_UP); the
  ``<visual_scene>`` node tree (``<matrix>``, ``<translate>``, ``<rotate>``, ``<scale>``,
  ``<instance_geometry>``, ``<instance_node>``, nested ``<node>``); without a visual scene every
  geometry is drawn untransformed. Colours: ``<bind_material>`` -> material -> effect
  ``<diffuse><color>`` (textures are not drawn; such parts are grey). Skins, morphs, controllers,
  ``<lines>``, textures and animations are ignored.

Mesh file names: ``package://PKG/rest`` is looked up in ``package_dirs`` (a mapping
``{PKG: folder}``, or a list of folders that hold package folders), then in the folders above the
URDF file (a folder named PKG, ``<dir>/PKG`` or ``<dir>/share/PKG``), then in ``ROS_PACKAGE_PATH``
and ``AMENT_PREFIX_PATH``; ``file://`` is stripped; relative names are relative to the URDF folder
(the current folder for a model without a file). A mesh that cannot be found or read gives a
warning naming the link and the file, and that link is drawn as part of the stick figure instead.

Meshes with more triangles in all than ``max_triangles`` are decimated by vertex clustering; when
the meshes are under the budget, what is left is spent on splitting long triangles, which the
painter's algorithm (depth sort by triangle centre) orders better.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import re
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import resources
from typing import Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "Mesh",
    "MeshError",
    "Visual",
    "decimate",
    "load_mesh",
    "parse_visuals",
    "resolve_mesh_path",
    "write_html",
]

DEFAULT_RGBA = (0.7, 0.7, 0.72, 1.0)
_EPS = 1e-12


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
    """One URDF ``<visual>`` of ``link``: ``kind`` is ``box``/``cylinder``/``sphere``/``mesh``;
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
# mesh files


def load_mesh(path: str) -> Mesh:
    """Reads an STL, OBJ or DAE file (by extension, then by content); raises MeshError."""
    ext = os.path.splitext(path)[1].lower()
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise MeshError(f"cannot read '{path}': {exc}") from exc
    try:
        if ext == ".stl":
            mesh = _load_stl(data)
        elif ext == ".obj":
            mesh = _load_obj(data, os.path.dirname(path))
        elif ext == ".dae":
            mesh = _load_dae(data)
        else:
            raise MeshError(f"unsupported mesh format '{ext or path}' (STL, OBJ and DAE are read)")
    except MeshError:
        raise
    except Exception as exc:  # malformed files: any parse failure is a MeshError
        raise MeshError(f"cannot parse '{path}': {type(exc).__name__}: {exc}") from exc
    if mesh.n_triangles == 0:
        raise MeshError(f"'{path}' has no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise MeshError(f"'{path}' has non-finite vertices")
    return mesh


def _weld(tri_vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3, 3) triangle corners -> unique vertices and faces."""
    flat = np.ascontiguousarray(tri_vertices.reshape(-1, 3), dtype=np.float32)
    uniq, inv = np.unique(flat, axis=0, return_inverse=True)
    return uniq.astype(np.float64), inv.reshape(-1, 3).astype(np.int64)


def _load_stl(data: bytes) -> Mesh:
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if len(data) == 84 + 50 * n or not data[:5].lower() == b"solid" or b"facet" not in data[:2048]:
            if len(data) < 84 + 50 * n:
                raise MeshError(f"binary STL truncated ({n} triangles announced)")
            dt = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
            rec = np.frombuffer(data, dtype=dt, count=n, offset=84)
            v, f = _weld(rec["v"])
            return _compact(Mesh(v, f))
    text = data.decode("latin-1")
    nums = re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
    if not nums or len(nums) % 3:
        raise MeshError("ASCII STL without complete facets")
    v, f = _weld(np.array(nums, dtype=np.float64).reshape(-1, 3, 3))
    return _compact(Mesh(v, f))


def _read_mtl(path: str) -> dict[str, tuple]:
    out: dict[str, list] = {}
    cur = None
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                parts = line.split()
                if not parts:
                    continue
                if parts[0] == "newmtl":
                    cur = " ".join(parts[1:])
                    out[cur] = [0.7, 0.7, 0.72, 1.0]
                elif cur is not None and parts[0] == "Kd" and len(parts) >= 4:
                    out[cur][:3] = [float(x) for x in parts[1:4]]
                elif cur is not None and parts[0] == "d" and len(parts) >= 2:
                    out[cur][3] = float(parts[1])
    except OSError:
        return {}
    # an (almost) invisible material is an exporter's quirk, never the intent: drawn opaque
    # ("Tr" is ignored: exporters disagree whether it is transparency or opacity)
    return {k: tuple(v[:3]) + ((v[3] if v[3] > 0.05 else 1.0),) for k, v in out.items()}


def _load_obj(data: bytes, folder: str) -> Mesh:
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    face_mat: list[int] = []
    mats: dict[str, tuple] = {}
    palette: list[tuple] = [(math.nan,) * 4]
    pal_index: dict[str, int] = {}
    cur = 0
    for raw in data.decode("utf-8", errors="replace").splitlines():
        line = raw.strip()
        if not line or line[0] == "#":
            continue
        parts = line.split()
        key = parts[0]
        if key == "v":
            verts.append((float(parts[1]), float(parts[2]), float(parts[3])))
        elif key == "f":
            idx = []
            nv = len(verts)
            for tok in parts[1:]:
                i = int(tok.split("/", 1)[0])
                idx.append(i - 1 if i > 0 else nv + i)
            for k in range(1, len(idx) - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))
                face_mat.append(cur)
        elif key == "mtllib":
            for name in line[len("mtllib"):].split():
                mats.update(_read_mtl(os.path.join(folder, name)))
        elif key == "usemtl":
            name = line[len("usemtl"):].strip()
            if name in mats:
                if name not in pal_index:
                    pal_index[name] = len(palette)
                    palette.append(mats[name])
                cur = pal_index[name]
            else:
                cur = 0
    if not faces:
        raise MeshError("OBJ without faces")
    v = np.array(verts, dtype=np.float64).reshape(-1, 3)
    f = np.array(faces, dtype=np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError("OBJ face index out of range")
    colors = None
    if len(palette) > 1:
        colors = np.array(palette, dtype=np.float64)[np.array(face_mat)]
    return _compact(Mesh(v, f, colors))


# Collada ---------------------------------------------------------------------------------------


def _strip_ns(root: ET.Element) -> ET.Element:
    for el in root.iter():
        if isinstance(el.tag, str) and "}" in el.tag:
            el.tag = el.tag.split("}", 1)[1]
    return root


def _ints(text: str | None) -> np.ndarray:
    if not text or not text.strip():
        return np.zeros(0, dtype=np.int64)
    return np.array(text.split(), dtype=np.int64)


def _node_matrix(node: ET.Element) -> np.ndarray:
    m = np.eye(4)
    for ch in node:
        tag = ch.tag
        if tag == "matrix":
            m = m @ np.array(ch.text.split(), dtype=np.float64).reshape(4, 4)
        elif tag == "translate":
            t = np.eye(4)
            t[:3, 3] = np.array(ch.text.split(), dtype=np.float64)
            m = m @ t
        elif tag == "rotate":
            x, y, z, ang = (float(s) for s in ch.text.split())
            m = m @ _axis_angle(np.array([x, y, z]), math.radians(ang))
        elif tag == "scale":
            m = m @ np.diag(list(np.array(ch.text.split(), dtype=np.float64)) + [1.0])
    return m


def _axis_angle(axis: np.ndarray, ang: float) -> np.ndarray:
    m = np.eye(4)
    n = np.linalg.norm(axis)
    if n < _EPS:
        return m
    x, y, z = axis / n
    c, s, C = math.cos(ang), math.sin(ang), 1 - math.cos(ang)
    m[:3, :3] = [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                 [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                 [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]
    return m


def _load_dae(data: bytes) -> Mesh:
    root = _strip_ns(ET.fromstring(data))
    ids = {el.get("id"): el for el in root.iter() if el.get("id")}

    def ref(url: str | None):
        if not url:
            return None
        return ids.get(url[1:] if url.startswith("#") else url)

    unit = 1.0
    up = "Z_UP"
    asset = root.find("asset")
    if asset is not None:
        u = asset.find("unit")
        if u is not None and u.get("meter"):
            unit = float(u.get("meter"))
        ua = asset.find("up_axis")
        if ua is not None and ua.text:
            up = ua.text.strip().upper()

    def source_array(src: ET.Element) -> np.ndarray:
        fa = src.find("float_array")
        if fa is None:
            raise MeshError(f"source '{src.get('id')}' has no float_array")
        vals = np.array((fa.text or "").split(), dtype=np.float64)
        stride, offset = 3, 0
        acc = src.find("technique_common/accessor")
        if acc is not None:
            stride = int(acc.get("stride", 3))
            offset = int(acc.get("offset", 0))
        count = (len(vals) - offset) // stride
        arr = vals[offset: offset + count * stride].reshape(count, stride)
        return arr[:, :3]

    def material_color(mat_id: str | None):
        mat = ids.get(mat_id) if mat_id else None
        if mat is None:
            return None
        eff = ref(mat.find("instance_effect").get("url")) if mat.find("instance_effect") is not None else None
        if eff is None:
            return None
        for shader in ("phong", "lambert", "blinn", "constant"):
            for sh in eff.iter(shader):
                d = sh.find("diffuse/color") if shader != "constant" else sh.find("emission/color")
                if d is not None and d.text:
                    vals = [float(x) for x in d.text.split()]
                    rgba = (vals + [1.0] * 4)[:4]
                    tr = sh.find("transparency/float")
                    if tr is not None and tr.text:
                        try:
                            t = float(tr.text)
                            if 0.0 < t < 1.0:  # opaque files say 1 (A_ONE) or 0 (RGB_ZERO)
                                rgba[3] = t
                        except ValueError:
                            pass
                    rgba = [min(1.0, max(0.0, c)) for c in rgba]
                    return tuple(_srgb(c) for c in rgba[:3]) + (rgba[3],)
        return None

    geom_cache: dict[str, list[tuple[np.ndarray, np.ndarray, str | None]]] = {}

    def geometry_prims(geo: ET.Element):
        gid = geo.get("id") or str(id(geo))
        if gid in geom_cache:
            return geom_cache[gid]
        out = []
        mesh = geo.find("mesh")
        if mesh is None:
            geom_cache[gid] = out
            return out
        positions = None
        vtx = mesh.find("vertices")
        vtx_id = vtx.get("id") if vtx is not None else None
        if vtx is not None:
            for inp in vtx.findall("input"):
                if inp.get("semantic") == "POSITION":
                    positions = source_array(ref(inp.get("source")))
        for prim in mesh:
            if prim.tag not in ("triangles", "polylist", "polygons", "trifans", "tristrips"):
                continue
            inputs = prim.findall("input")
            if not inputs:
                continue
            stride = max(int(i.get("offset", 0)) for i in inputs) + 1
            voff = None
            pos = positions
            for inp in inputs:
                sem = inp.get("semantic")
                if sem == "VERTEX":
                    voff = int(inp.get("offset", 0))
                    src = inp.get("source", "")
                    if vtx_id and src.lstrip("#") != vtx_id:
                        el = ref(src)
                        if el is not None and el.tag == "source":
                            pos = source_array(el)
                elif sem == "POSITION" and voff is None:
                    voff = int(inp.get("offset", 0))
                    pos = source_array(ref(inp.get("source")))
            if voff is None or pos is None:
                continue
            tris: list[np.ndarray] = []
            if prim.tag == "triangles":
                p = _ints(prim.findtext("p"))
                idx = p.reshape(-1, stride)[:, voff]
                tris.append(idx[: len(idx) // 3 * 3].reshape(-1, 3))
            elif prim.tag == "polylist":
                p = _ints(prim.findtext("p"))
                idx = p.reshape(-1, stride)[:, voff]
                vc = _ints(prim.findtext("vcount"))
                tris.append(_fan(idx, vc))
            else:
                polys = [_ints(pe.text).reshape(-1, stride)[:, voff] for pe in prim.findall("p")]
                for ph in prim.findall("ph"):
                    pe = ph.find("p")
                    if pe is not None:
                        polys.append(_ints(pe.text).reshape(-1, stride)[:, voff])
                for poly in polys:
                    if len(poly) < 3:
                        continue
                    if prim.tag == "tristrips":
                        k = np.arange(len(poly) - 2)
                        a, b, c = poly[k], poly[k + 1], poly[k + 2]
                        odd = (k % 2) == 1
                        a2 = np.where(odd, b, a)
                        b2 = np.where(odd, a, b)
                        tris.append(np.stack([a2, b2, c], axis=1))
                    else:
                        tris.append(_fan(poly, np.array([len(poly)])))
            if tris:
                f = np.concatenate(tris).astype(np.int64)
                if len(f) and (f.min() < 0 or f.max() >= len(pos)):
                    raise MeshError(f"index out of range in geometry '{gid}'")
                out.append((pos, f, prim.get("material")))
        geom_cache[gid] = out
        return out

    instances: list[tuple[ET.Element, np.ndarray, dict]] = []

    def walk(node: ET.Element, m: np.ndarray, depth: int = 0):
        if depth > 64:
            return
        m = m @ _node_matrix(node)
        for ch in node:
            if ch.tag == "instance_geometry":
                geo = ref(ch.get("url"))
                if geo is not None:
                    binds = {}
                    for im in ch.iter("instance_material"):
                        binds[im.get("symbol")] = (im.get("target") or "").lstrip("#")
                    instances.append((geo, m, binds))
            elif ch.tag == "node":
                walk(ch, m, depth + 1)
            elif ch.tag == "instance_node":
                sub = ref(ch.get("url"))
                if sub is not None:
                    walk(sub, m, depth + 1)

    scene = None
    ivs = root.find("scene/instance_visual_scene")
    if ivs is not None:
        scene = ref(ivs.get("url"))
    if scene is None:
        scene = root.find("library_visual_scenes/visual_scene")
    if scene is not None:
        for node in scene.findall("node"):
            walk(node, np.eye(4))
    if not instances:
        for geo in root.iter("geometry"):
            instances.append((geo, np.eye(4), {}))

    all_v, all_f, all_c = [], [], []
    base = 0
    any_color = False
    for geo, m, binds in instances:
        for pos, f, symbol in geometry_prims(geo):
            v = pos @ m[:3, :3].T + m[:3, 3]
            all_v.append(v)
            all_f.append(f + base)
            base += len(v)
            col = material_color(binds.get(symbol, symbol)) if symbol else None
            if col is not None:
                any_color = True
            all_c.append(np.tile(np.array(col if col is not None else (math.nan,) * 4), (len(f), 1)))
    if not all_f:
        raise MeshError("DAE without triangles in its meshes")
    v = np.concatenate(all_v) * unit
    if up == "Y_UP":
        v = v @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=np.float64).T
    elif up == "X_UP":
        v = v @ np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=np.float64).T
    f = np.concatenate(all_f)
    colors = np.concatenate(all_c) if any_color else None
    return _compact(Mesh(v, f, colors))


def _srgb(c: float) -> float:
    """Linear -> sRGB: DAE exporters (Blender, ...) write linear colours."""
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def _fan(idx: np.ndarray, vcount: np.ndarray) -> np.ndarray:
    out = []
    start = 0
    for n in vcount.tolist():
        if n >= 3:
            poly = idx[start: start + n]
            k = np.arange(1, n - 1)
            out.append(np.stack([np.full(n - 2, poly[0]), poly[k], poly[k + 1]], axis=1))
        start += n
    return np.concatenate(out) if out else np.zeros((0, 3), dtype=np.int64)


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


def _cluster(v: np.ndarray, f: np.ndarray, cell: float):
    lo = v.min(axis=0)
    g = np.floor((v - lo) / cell).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    uniq, inv = np.unique(key, return_inverse=True)
    inv = inv.reshape(-1)
    cnt = np.bincount(inv, minlength=len(uniq)).astype(np.float64)
    nv = np.stack([np.bincount(inv, weights=v[:, k], minlength=len(uniq)) / cnt for k in range(3)], axis=1)
    nf = inv[f]
    keep = (nf[:, 0] != nf[:, 1]) & (nf[:, 1] != nf[:, 2]) & (nf[:, 0] != nf[:, 2])
    idx_keep = np.nonzero(keep)[0]
    nf = nf[keep]
    if len(nf):
        _, first = np.unique(np.sort(nf, axis=1), axis=0, return_index=True)
        first.sort()
        nf = nf[first]
        idx_keep = idx_keep[first]
    return nv, nf, idx_keep


def decimate(mesh: Mesh, target: int) -> Mesh:
    """A mesh of at most ``target`` triangles made by vertex clustering (a uniform grid whose
    cell size is searched for; each cell's vertices merge into their mean); ``mesh`` itself when
    it is small enough already."""
    target = max(int(target), 1)
    if mesh.n_triangles <= target:
        return mesh
    v, f = mesh.vertices, mesh.faces
    diag = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    if diag <= 0:
        return Mesh(v[:3], f[:1], mesh.colors[:1] if mesh.colors is not None else None)
    lo, hi = diag * 1e-5, diag  # hi always gives <= a few triangles
    best = None
    for _ in range(22):
        mid = math.sqrt(lo * hi)
        nv, nf, kept = _cluster(v, f, mid)
        if len(nf) <= target:
            best = (nv, nf, kept)
            hi = mid
        else:
            lo = mid
        if hi / lo < 1.02:
            break
    if best is None:
        best = _cluster(v, f, hi)
    nv, nf, kept = best
    colors = mesh.colors[kept] if mesh.colors is not None else None
    out = Mesh(nv, nf, colors)
    if len(nf) == 0:
        return out
    used = np.unique(nf)
    remap = np.full(len(nv), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Mesh(nv[used], remap[nf], colors)


# ----------------------------------------------------------------------------------------------
# primitives (unit size: scaled by each part's matrix)


def _grid_face(o, u, w, nu: int, nw: int, verts: list, faces: list) -> None:
    """A parallelogram o + [0,1] u + [0,1] w as nu x nw quads, facing u x w."""
    base = len(verts)
    for i in range(nu + 1):
        for j in range(nw + 1):
            verts.append(o + u * (i / nu) + w * (j / nw))
    for i in range(nu):
        for j in range(nw):
            a = base + i * (nw + 1) + j
            b, c, d = a + (nw + 1), a + (nw + 1) + 1, a + 1
            faces += [(a, b, c), (a, c, d)]


def _unit_box(nx: int = 1, ny: int = 1, nz: int = 1) -> Mesh:
    """The cube [-0.5, 0.5]^3, each face split into a grid (long triangles sort badly)."""
    X, Y, Z = np.eye(3)
    h = -0.5 * np.ones(3)
    verts: list = []
    faces: list = []
    _grid_face(h + X, Y, Z, ny, nz, verts, faces)  # +x
    _grid_face(h, Z, Y, nz, ny, verts, faces)  # -x
    _grid_face(h + Y, Z, X, nz, nx, verts, faces)  # +y
    _grid_face(h, X, Z, nx, nz, verts, faces)  # -y
    _grid_face(h + Z, X, Y, nx, ny, verts, faces)  # +z
    _grid_face(h, Y, X, ny, nx, verts, faces)  # -z
    return _compact(Mesh(np.array(verts, dtype=np.float64), np.array(faces)))


def _unit_cylinder(nh: int = 1, nr: int = 1, n: int = 24) -> Mesh:
    """Radius 1, length 1 along z, centred; ``nh`` bands along z, ``nr`` rings on each cap."""
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    verts = []
    for k in range(nh + 1):  # side rings, bottom to top
        verts += [(x, y, -0.5 + k / nh) for x, y in ring]
    f = []
    for k in range(nh):
        for i in range(n):
            j = (i + 1) % n
            a, b = k * n + i, k * n + j
            f += [(a, b, b + n), (a, b + n, a + n)]
    for z, top in ((-0.5, False), (0.5, True)):
        centre = len(verts)
        verts.append((0.0, 0.0, z))
        rings = [centre]
        for m in range(1, nr + 1):
            rings.append(len(verts))
            verts += [(x * m / nr, y * m / nr, z) for x, y in ring]
        for i in range(n):
            j = (i + 1) % n
            o = rings[1]
            f.append((centre, o + i, o + j) if top else (centre, o + j, o + i))
            for m in range(1, nr):
                ii, oo = rings[m], rings[m + 1]
                if top:
                    f += [(ii + i, oo + i, oo + j), (ii + i, oo + j, ii + j)]
                else:
                    f += [(ii + i, oo + j, oo + i), (ii + i, ii + j, oo + j)]
    return _compact(Mesh(np.array(verts, dtype=np.float64), np.array(f)))


def _unit_sphere(n_lat: int = 10, n_lon: int = 20) -> Mesh:
    v = [[0, 0, -1.0]]
    for i in range(1, n_lat):
        th = -np.pi / 2 + np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            v.append([math.cos(th) * math.cos(ph), math.cos(th) * math.sin(ph), math.sin(th)])
    v.append([0, 0, 1.0])
    top = len(v) - 1

    def r(i, j):
        return 1 + (i - 1) * n_lon + (j % n_lon)

    f = []
    for j in range(n_lon):
        f.append((0, r(1, j + 1), r(1, j)))
        f.append((top, r(n_lat - 1, j), r(n_lat - 1, j + 1)))
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            f += [(r(i, j), r(i, j + 1), r(i + 1, j + 1)), (r(i, j), r(i + 1, j + 1), r(i + 1, j))]
    return Mesh(np.array(v), np.array(f))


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


def _urdf_source(model) -> tuple[str | None, str | None]:
    """The URDF text the model was read from, and its path (None for a string or bundled model)."""
    return model.urdf_xml, model.urdf_path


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


def _fit_budget(geoms: list, budget: int) -> None:
    """Decimates ``geoms`` (each drawn ``uses`` times) to about ``budget`` triangles in all."""
    orig = [g.mesh for g in geoms]
    total = sum(len(m.faces) * g.uses for m, g in zip(orig, geoms))
    scale = budget / max(total, 1)
    best = None
    for _ in range(4):  # clustering lands below its target: raise the targets while it fits
        meshes = [decimate(m, max(int(len(m.faces) * scale), 4)) for m in orig]
        got = sum(len(m.faces) * g.uses for m, g in zip(meshes, geoms))
        if got <= budget and (best is None or got > best[0]):
            best = (got, meshes)
        if got > budget:
            scale *= 0.9 * budget / got
        elif got > 0.9 * budget:
            break
        else:
            scale *= min(4.0, budget / max(got, 1))
    if best is None:
        best = (0, [decimate(m, 4) for m in orig])
    for g, m in zip(geoms, best[1]):
        g.mesh = m


def _refine(geoms: list, budget: int, ratio: float = 0.25, passes: int = 6) -> None:
    """Splits the triangles whose longest edge exceeds ``ratio`` times their mesh's size, longest
    first, at the midpoint of that edge (winding kept), adding at most ``budget`` triangles."""
    for _ in range(passes):
        cands = []
        for gi, g in enumerate(geoms):
            v, f = g.mesh.vertices, g.mesh.faces
            if len(f) == 0:
                continue
            diag = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) or 1.0
            e = np.stack([np.linalg.norm(v[f[:, 1]] - v[f[:, 2]], axis=1),
                          np.linalg.norm(v[f[:, 2]] - v[f[:, 0]], axis=1),
                          np.linalg.norm(v[f[:, 0]] - v[f[:, 1]], axis=1)], axis=1)
            r = e.max(axis=1) / diag
            idx = np.nonzero(r > ratio)[0]
            if len(idx):
                cands.append((gi, idx, r[idx], e[idx].argmax(axis=1)))
        if not cands or budget <= 0:
            return
        allr = np.concatenate([c[2] for c in cands])
        cost = np.concatenate([np.full(len(c[1]), geoms[c[0]].uses) for c in cands])
        order = np.argsort(-allr, kind="stable")
        fits = np.cumsum(cost[order]) <= budget
        if not fits.any():
            return
        chosen = np.zeros(len(allr), dtype=bool)
        chosen[order[fits]] = True
        budget -= int(cost[chosen].sum())
        off = 0
        for gi, idx, _, opp in cands:
            sel = chosen[off: off + len(idx)]
            off += len(idx)
            if sel.any():
                geoms[gi].mesh = _split(geoms[gi].mesh, idx[sel], opp[sel])


def _split(mesh: Mesh, tris: np.ndarray, opp: np.ndarray) -> Mesh:
    v, f = mesh.vertices, mesh.faces
    sub = f[tris]
    k = np.arange(len(tris))
    a = sub[k, opp]
    b = sub[k, (opp + 1) % 3]
    c = sub[k, (opp + 2) % 3]
    key = np.stack([np.minimum(b, c), np.maximum(b, c)], axis=1)
    ukey, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    mid = 0.5 * (v[ukey[:, 0]] + v[ukey[:, 1]])
    m = len(v) + inv
    nv = np.vstack([v, mid])
    f2 = f.copy()
    f2[tris] = np.stack([a, b, m], axis=1)
    nf = np.vstack([f2, np.stack([a, m, c], axis=1)])
    colors = None
    if mesh.colors is not None:
        colors = np.vstack([mesh.colors, mesh.colors[tris]])
    return Mesh(nv, nf, colors)


def _segments(length: float, seg_len: float, most: int = 6) -> int:
    if not math.isfinite(seg_len) or seg_len <= 0 or not length > 0:
        return 1
    return int(min(most, max(1, math.ceil(abs(length) / seg_len - 1e-9))))


@dataclass
class _Geom:
    mesh: Mesh
    uses: int = 0
    cull: bool = True


@dataclass
class _Scene:
    geoms: list[_Geom] = field(default_factory=list)
    parts: list[dict] = field(default_factory=list)  # link (frame index), geom, matrix, rgba


def write_html(model, traj, path, *, title: str | None = None, max_fps: float = 60,
               package_dirs: Mapping[str, str] | Sequence[str] | str | None = None,
               max_triangles: int = 30000) -> list[str]:
    """Writes a self-contained HTML replay of ``traj`` (``traj.t`` (n,), ``traj.q`` (n, nq)) for
    ``model`` to ``path``; returns the warnings (meshes that could not be loaded, ...).

    At most ``max_fps`` samples per second of simulated time are embedded (the samples nearest
    to a 1/max_fps grid); meshes are decimated to ``max_triangles`` triangles in all."""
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

    sel = _select_samples(t, max_fps)
    times = t[sel]
    frames = np.stack([np.asarray(model.frame_placements(q[i]), dtype=np.float64) for i in sel])
    frame_names = list(model.frame_names)
    fidx = {n: i for i, n in enumerate(frame_names)}

    xml, urdf_path = _urdf_source(model)
    urdf_dir = os.path.dirname(os.path.abspath(urdf_path)) if urdf_path else None
    visuals: dict[str, list[Visual]] = {}
    joints: list[tuple[str, str]] = []
    if xml is not None:
        visuals = parse_visuals(xml, warnings)
        joints = _urdf_joints(xml)
    elif getattr(model, "source_format", None) == "mjcf":
        warnings.append("the model was read from MJCF, whose geoms the replay does not draw: only the stick figure is drawn")
    else:
        warnings.append("the model carries no URDF text: only the stick figure is drawn")

    scene = _Scene()
    prim_geoms: dict[str, int] = {}
    mesh_geoms: dict[str, int] = {}
    fallback: set[int] = set()

    # primitives are split into pieces of about a tenth of the robot's size (painter's order)
    pts = frames[:, :, :3, 3].reshape(-1, 3)
    robot_size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    seg_len = robot_size / 10 if robot_size > 1e-6 else math.inf

    def add_geom(key: str, table: dict, make) -> int:
        if key not in table:
            table[key] = len(scene.geoms)
            scene.geoms.append(_Geom(make()))
        return table[key]

    for link, vis_list in visuals.items():
        if link not in fidx:
            warnings.append(f"link '{link}' is not a frame of the model; its visuals are skipped")
            continue
        li = fidx[link]
        for vis in vis_list:
            local = vis.origin.copy()
            if vis.kind == "box":
                n = [_segments(x, seg_len) for x in vis.size]
                g = add_geom(f"box{n}", prim_geoms, lambda n=n: _unit_box(*n))
                local = local @ np.diag(list(vis.size) + [1.0])
            elif vis.kind == "cylinder":
                n = (_segments(vis.length, seg_len), _segments(vis.radius, seg_len, 4))
                g = add_geom(f"cylinder{n}", prim_geoms, lambda n=n: _unit_cylinder(*n))
                local = local @ np.diag([vis.radius, vis.radius, vis.length, 1.0])
            elif vis.kind == "sphere":
                g = add_geom("sphere", prim_geoms, _unit_sphere)
                local = local @ np.diag([vis.radius] * 3 + [1.0])
            else:
                resolved = resolve_mesh_path(vis.filename, urdf_dir, package_dirs)
                if resolved is None:
                    warnings.append(f"link '{link}': mesh '{vis.filename}' not found; drawn as a stick figure")
                    fallback.add(li)
                    continue
                if resolved not in mesh_geoms:
                    try:
                        mesh = load_mesh(resolved)
                    except MeshError as exc:
                        warnings.append(f"link '{link}': mesh '{vis.filename}' could not be read ({exc}); "
                                        "drawn as a stick figure")
                        fallback.add(li)
                        mesh_geoms[resolved] = -1
                        continue
                    mesh_geoms[resolved] = len(scene.geoms)
                    scene.geoms.append(_Geom(mesh))
                g = mesh_geoms[resolved]
                if g < 0:
                    warnings.append(f"link '{link}': mesh '{vis.filename}' could not be read; drawn as a stick figure")
                    fallback.add(li)
                    continue
                local = local @ np.diag(list(vis.scale) + [1.0])
            scene.geoms[g].uses += 1
            scene.parts.append({"frame": li, "geom": g, "m": local, "rgba": vis.rgba})

    # triangle budget: decimate mesh geometries in proportion to their share, then spend what
    # is left on splitting long triangles (the painter's algorithm orders small ones better)
    mesh_ids = sorted(set(mesh_geoms.values()) - {-1})
    prim_total = sum(len(scene.geoms[g].mesh.faces) * scene.geoms[g].uses for g in prim_geoms.values())
    budget = max(max_triangles - prim_total, 0)
    before = sum(len(scene.geoms[g].mesh.faces) * scene.geoms[g].uses for g in mesh_ids)
    if before > budget:
        _fit_budget([scene.geoms[g] for g in mesh_ids if scene.geoms[g].uses], int(budget * 0.9))
        after = sum(len(scene.geoms[g].mesh.faces) * scene.geoms[g].uses for g in mesh_ids)
        warnings.append(f"meshes decimated from {before} to {after} triangles (max_triangles={max_triangles})")
    else:
        after = before
    if mesh_ids and after < budget:
        _refine([scene.geoms[g] for g in mesh_ids if scene.geoms[g].uses], budget - after)

    for gi in set(mesh_geoms.values()) - {-1}:
        geom = scene.geoms[gi]
        m = geom.mesh
        geom.cull = _closed_and_oriented(m.faces)
        if geom.cull and _signed_volume(m.vertices, m.faces) < 0:
            geom.mesh = Mesh(m.vertices, m.faces[:, ::-1].copy(), m.colors)

    # parts: split meshes with per-face colours into one part per colour (when the URDF has none)
    geoms_out = []
    geom_tris: list[int] = []
    geom_map: dict[tuple[int, int], int] = {}
    parts_out = []
    vis_frames = sorted({p["frame"] for p in scene.parts} | fallback)
    link_slot = {fi: k for k, fi in enumerate(vis_frames)}

    def emit_geom(gi: int, sub: int, mesh: Mesh, cull: bool) -> int:
        key = (gi, sub)
        if key not in geom_map:
            v = mesh.vertices.astype("<f4")
            fi = mesh.faces.astype("<u2" if len(v) < 65536 else "<u4")
            geom_map[key] = len(geoms_out)
            geom_tris.append(len(fi))
            geoms_out.append({"v": _b64(v), "i": _b64(fi), "u32": bool(len(v) >= 65536), "cull": cull,
                              "lo": mesh.vertices.min(axis=0).tolist(), "hi": mesh.vertices.max(axis=0).tolist()})
        return geom_map[key]

    split_cache: dict[int, list[tuple[Mesh, tuple]]] = {}
    for p in scene.parts:
        geom = scene.geoms[p["geom"]]
        m = geom.mesh
        pieces: list[tuple[int, Mesh, tuple]]
        if p["rgba"] is None and m.colors is not None:
            if p["geom"] not in split_cache:
                cols = np.nan_to_num(m.colors, nan=-1.0)
                uniq, inv = np.unique(cols, axis=0, return_inverse=True)
                inv = inv.reshape(-1)
                lst = []
                for k, c in enumerate(uniq):
                    sub = _compact(Mesh(m.vertices, m.faces[inv == k]))
                    rgba = DEFAULT_RGBA if c[0] < 0 else tuple(float(x) for x in c)
                    lst.append((sub, rgba))
                split_cache[p["geom"]] = lst
            pieces = [(k + 1, sub, rgba) for k, (sub, rgba) in enumerate(split_cache[p["geom"]])]
        else:
            pieces = [(0, m, p["rgba"] or DEFAULT_RGBA)]
        for sub_id, sub, rgba in pieces:
            if sub.n_triangles == 0:
                continue
            g = emit_geom(p["geom"], sub_id, sub, geom.cull)
            parts_out.append({"link": link_slot[p["frame"]], "geom": g,
                              "m": [round(float(x), 9) for x in p["m"][:3, :].reshape(-1)],
                              "rgba": [round(float(c), 4) for c in rgba]})

    # link placements: rotation (row-major) + translation, float32
    nf = len(times)
    poses = np.zeros((nf, len(vis_frames), 12), dtype="<f4")
    for k, fi in enumerate(vis_frames):
        poses[:, k, :9] = frames[:, fi, :3, :3].reshape(nf, 9)
        poses[:, k, 9:] = frames[:, fi, :3, 3]

    # stick figure: all frames, edges = URDF joints (else body parents)
    edges: list[list[int]] = []
    if joints:
        for parent, child in joints:
            if parent in fidx and child in fidx:
                edges.append([fidx[parent], fidx[child]])
    else:
        bodies = list(model.frame_bodies)
        body_frame = {}
        for i, b in enumerate(bodies):
            body_frame.setdefault(b, i)
        parents = list(model.parents)
        for i, b in enumerate(bodies):
            if body_frame[b] != i:
                edges.append([body_frame[b], i])
            elif b > 0 and parents[b] in body_frame and body_frame[parents[b]] != i:
                edges.append([body_frame[parents[b]], i])
    points = frames[:, :, :3, 3].astype("<f4")

    # bounding box over the motion
    lo = points.reshape(-1, 3).min(axis=0).astype(np.float64)
    hi = points.reshape(-1, 3).max(axis=0).astype(np.float64)
    for p in parts_out:
        g = geoms_out[p["geom"]]
        glo, ghi = np.array(g["lo"]), np.array(g["hi"])
        corners = np.array([[x, y, z] for x in (glo[0], ghi[0]) for y in (glo[1], ghi[1]) for z in (glo[2], ghi[2])])
        mm = np.array(p["m"]).reshape(3, 4)
        c_link = corners @ mm[:, :3].T + mm[:, 3]
        R = poses[:, p["link"], :9].reshape(nf, 3, 3).astype(np.float64)
        tr = poses[:, p["link"], 9:].astype(np.float64)
        w = np.einsum("fij,cj->fci", R, c_link) + tr[:, None, :]
        lo = np.minimum(lo, w.reshape(-1, 3).min(axis=0))
        hi = np.maximum(hi, w.reshape(-1, 3).max(axis=0))

    name = getattr(model, "name", "") or "robot"
    page_title = title if title is not None else f"{name} — treedyn replay"
    data = {
        "version": 1,
        "title": page_title,
        "model": name,
        "times": [round(float(x), 9) for x in times],
        "links": [{"name": frame_names[fi], "fallback": fi in fallback} for fi in vis_frames],
        "poses": _b64(poses),
        "geoms": geoms_out,
        "parts": parts_out,
        "stick": {"names": frame_names, "points": _b64(points), "edges": edges,
                  "fallback": sorted(fallback)},
        "bbox": [float(x) for x in lo] + [float(x) for x in hi],
        "triangles": int(sum(geom_tris[p["geom"]] for p in parts_out)),
        "warnings": warnings,
    }
    js = resources.files("treedyn").joinpath("replay_viewer.js").read_text(encoding="utf-8")
    if "</script" in js.lower():
        raise RuntimeError("replay_viewer.js must not contain '</script'")
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False)
    payload = payload.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    doc = _PAGE.format(title=html.escape(page_title), heading=html.escape(page_title),
                       data=payload, js=js)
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
#bar button {{ font: inherit; padding: 3px 10px; border: 1px solid #bbb; border-radius: 4px;
               background: #f8f8f8; cursor: pointer; }}
#bar button[aria-pressed="true"] {{ background: #dde7f7; border-color: #7f9fd0; }}
#time {{ flex: 1 1 160px; min-width: 100px; }}
#time-label {{ font-variant-numeric: tabular-nums; min-width: 110px; }}
#view {{ position: relative; flex: 1 1 auto; min-height: 200px; }}
#canvas {{ position: absolute; inset: 0; width: 100%; height: 100%; display: block; touch-action: none;
           cursor: grab; }}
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
<input id="time" type="range" min="0" max="1" step="any" value="0" aria-label="time">
<span id="time-label">0.000 s</span>
<button id="stick" type="button" aria-pressed="false" title="stick figure of the kinematic tree">Stick figure</button>
<button id="meshes" type="button" aria-pressed="true" title="link geometry">Geometry</button>
<button id="reset" type="button" title="frame the robot again">Reset view</button>
</div>
<div id="view">
<canvas id="canvas"></canvas>
<div id="help">drag: rotate · shift-drag / right-drag: pan · wheel: zoom</div>
</div>
<script type="application/json" id="treedyn-data">{data}</script>
<script>
{js}
</script>
</body>
</html>
"""
# ----------------------------------------------------------------------------------------------
# mesh files (read by trimesh; pycollada reads DAE for it)

MESH_FORMATS = (".stl", ".obj", ".dae", ".ply", ".off", ".glb", ".gltf")
_UP = {"Y_UP": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),  # (x, y, z) -> (x, -z, y)
       "X_UP": np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])}


def _dae_asset(path: str) -> tuple[float, str]:
    """``<unit meter>`` and ``<up_axis>`` of a Collada file (1 and Z_UP when absent); trimesh
    keeps the file's units and axes."""
    unit, up = 1.0, "Z_UP"
    try:
        for _, el in ET.iterparse(path, events=("end",)):
            tag = el.tag.rsplit("}", 1)[-1]
            if tag == "unit" and el.get("meter"):
                unit = float(el.get("meter"))
            elif tag == "up_axis" and el.text:
                up = el.text.strip().upper()
            elif tag == "asset":
                break
    except (ET.ParseError, ValueError) as exc:
        raise MeshError(f"cannot parse '{path}': {exc}") from exc
    return unit, up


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


def _load_trimesh(path: str) -> Mesh:
    """Reads a mesh file with trimesh: STL, OBJ (with its MTL colours), Collada DAE (through
    pycollada; ``<unit meter>`` is applied and Y_UP/X_UP turned to Z_UP), PLY, OFF, glTF. The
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
    unit, up = _dae_asset(path) if ext == ".dae" else (1.0, "Z_UP")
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
    if up in _UP:
        v = v @ _UP[up].T
    f = np.concatenate(fs)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"'{path}' has faces that index missing vertices")
    if not np.all(np.isfinite(v)):
        raise MeshError(f"'{path}' has non-finite vertices")
    mesh = _compact(Mesh(v, f, np.concatenate(cs) if any_color else None))
    if mesh.n_triangles == 0:
        raise MeshError(f"'{path}' has no triangles")
    return mesh


