"""A scene's size, checked on its parsed XML before MuJoCo compiles it.

MuJoCo allocates what a scene asks for: ``<size memory="3G"/>`` or ``nuserdata="2000000000"`` in a
100-byte file, a 20000 x 20000 ``hfield`` (6 GB), a 40000 x 40000 texture, nested
``<replicate count="1000">`` (10^9 bodies), and it reads every ``<include>`` and asset file itself
(a FIFO would block it for ever). :func:`check_scene` reads the scene and its includes through
:func:`mjrotor.util.safeio.read_regular_file` (each a regular file within the size limit), parses
them (no DTD, so no entity can expand), and refuses, with the element and the limit, a scene that
asks for more than the limits below; every asset file it names (meshes, textures, height fields,
skins) must be a regular file within the size limit (a PNG's width and height are read from its
header). What MuJoCo still refuses after that is its own one-line error; the compiled model's
sizes are checked again (:func:`check_model`).
"""

from __future__ import annotations

import math
import os
import re
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..util.envlimit import env_limit
from ..util.errors import InputError
from ..util.safeio import FileRefused, check_regular_file, read_regular_file, read_regular_head

MAX_SCENE_BYTES = 16 * 1024**2  # each file of a scene: the MJCF, its includes, its mesh, texture, hfield files
MAX_INCLUDES = 100  # files included, all levels
MAX_INCLUDE_DEPTH = 16
MAX_BODIES = 5_000  # bodies, replicas counted (the shipped scenes have about ten)
MAX_GEOMS = 20_000
MAX_MEMORY_BYTES = 256 * 1024**2  # <size memory=...>: MuJoCo's arena for contacts and constraints
MAX_USERDATA = 1_000_000  # <size nuserdata=...> (doubles)
MAX_USER_FIELDS = 1_000  # <size nuser_body=...> and the other per-element user numbers, each
MAX_KEYS = 1_000  # <size nkey=...>
MAX_HFIELD_SAMPLES = 4_000_000  # nrow x ncol of one height field (2,000 x 2,000)
MAX_TEXTURE_PIXELS = 4096 * 4096  # width x height of one texture (a cube map: of each face)
MAX_REPLICATE = 10_000  # one <replicate count=...>
MAX_BUILTIN_MESH_PARAM = 64  # a <mesh builtin=...>'s resolution numbers

USER_FIELDS = ("nuser_body", "nuser_jnt", "nuser_geom", "nuser_site", "nuser_cam", "nuser_tendon",
               "nuser_actuator", "nuser_sensor")
ASSET_FILE_ATTRIBUTES = {
    "mesh": ("file",),
    "skin": ("file",),
    "hfield": ("file",),
    "texture": ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback"),
}
MEMORY_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4, "P": 1024**5, "E": 1024**6}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def max_scene_bytes() -> int:
    return env_limit("MJROTOR_SCENE_MAX_BYTES", MAX_SCENE_BYTES)


def max_bodies() -> int:
    return env_limit("MJROTOR_SCENE_MAX_BODIES", MAX_BODIES)


def max_memory() -> int:
    return env_limit("MJROTOR_SCENE_MAX_MEMORY", MAX_MEMORY_BYTES)


@dataclass
class _Scene:
    path: Path
    main_dir: Path
    files: int = 0
    bodies: float = 0.0
    geoms: float = 0.0
    dirs: dict[str, str] = field(default_factory=dict)  # compiler meshdir/texturedir/assetdir


def check_scene(path: str | os.PathLike) -> str:
    """Read ``path`` and its includes within the limits and check what the scene asks for; return its
    text. InputError ``scene PATH: ...`` (one line: the element, its value and the limit)."""
    path = Path(path)
    scene = _Scene(path, path.parent)
    text = _read(scene, path, "the file")
    root = _parse(scene, path, text)
    _expand(scene, root, path.parent, 0)
    for compiler in root.iter("compiler"):
        for key in ("meshdir", "texturedir", "assetdir"):
            if key in compiler.attrib:
                scene.dirs.setdefault(key, compiler.attrib[key])
    _check_elements(scene, root)
    _count(scene, root, 1.0)
    if scene.bodies > max_bodies():
        raise _error(scene, f"{_count_text(scene.bodies)} bodies (replicas counted), more than the {max_bodies():,} "
                     "a scene may have (MJROTOR_SCENE_MAX_BODIES raises the limit)")
    if scene.geoms > MAX_GEOMS:
        raise _error(scene, f"{_count_text(scene.geoms)} geoms (replicas counted), more than the {MAX_GEOMS:,} a "
                     "scene may have")
    return text


def check_model(model, source: Path | str) -> None:
    """The compiled scene's sizes within the limits (what the XML did not say directly)."""
    where = f"scene {source}"
    if model.nbody - 1 > max_bodies():
        raise InputError(f"{where}: {model.nbody - 1:,} bodies, more than the {max_bodies():,} a scene may have "
                         "(MJROTOR_SCENE_MAX_BODIES raises the limit)")
    if model.ngeom > MAX_GEOMS:
        raise InputError(f"{where}: {model.ngeom:,} geoms, more than the {MAX_GEOMS:,} a scene may have")
    if model.narena > max_memory():
        raise InputError(f"{where}: MuJoCo's arena of {model.narena / 1024**2:,.0f} MiB is more than the "
                         f"{max_memory() / 1024**2:,.0f} MiB a scene may ask for (MJROTOR_SCENE_MAX_MEMORY)")
    if model.nuserdata > MAX_USERDATA:
        raise InputError(f"{where}: nuserdata {model.nuserdata:,}, more than {MAX_USERDATA:,}")


# ---------------------------------------------------------------------------------------------
# reading


def _read(scene: _Scene, path: Path, what: str) -> str:
    try:
        raw = read_regular_file(path, max_scene_bytes(), limit_name="MJROTOR_SCENE_MAX_BYTES")
    except FileRefused as exc:
        reason = exc.reason.replace("a regular file", "an MJCF file")
        raise _error(scene, reason if what == "the file" else f"{what} {path}: {reason}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise _error(scene, "not a text (UTF-8) file" if what == "the file" else
                     f"{what} {path}: not a text (UTF-8) file") from None
    if not text.strip():
        raise _error(scene, "the file is empty" if what == "the file" else f"{what} {path}: the file is empty")
    return text


_DTD = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
_COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)


def _parse(scene: _Scene, path: Path, text: str) -> ET.Element:
    """The XML of one file: no DTD (MuJoCo ignores one; refusing it means no entity ever expands)."""
    what = "" if path == scene.path else f"included file {path}: "
    if _DTD.search(text):
        raise _error(scene, f"{what}a DTD (<!DOCTYPE or <!ENTITY) is not allowed in a scene")
    try:  # MuJoCo's parser (tinyxml2) accepts "--" inside a comment, which strict XML does not
        root = ET.fromstring(_COMMENT.sub(" ", text))
    except ET.ParseError as exc:
        raise _error(scene, f"{what}{_unparsable(text, exc)}") from None
    if root.tag != "mujoco":
        raise _error(scene, f"{what}the root element is <{root.tag[:40]}>, expected <mujoco>")
    return root


def _unparsable(text: str, exc: ET.ParseError) -> str:
    """Why a file that is not well-formed XML is refused: MuJoCo's own message when MuJoCo refuses it
    too (asked only of a text that names no file, so that it reads nothing), else the parser's."""
    if "file" not in text:
        import mujoco

        from ..util.libwarnings import mujoco_warnings_kept

        try:
            with mujoco_warnings_kept():
                mujoco.MjSpec.from_string(text)
        except Exception as mj:  # MuJoCo's ValueError (its XML error)
            return f"MuJoCo cannot load it: {' '.join(str(mj).split())[:300]}"
    return f"not valid XML ({exc}); mjrotor reads a scene's sizes before MuJoCo loads it and cannot read this one"


def _expand(scene: _Scene, elem: ET.Element, including_dir: Path, depth: int) -> None:
    """Replace each ``<include file=...>`` below ``elem`` by the children of the file's root, as MuJoCo
    does (it looks in the main file's folder first, then in the including file's)."""
    i = 0
    while i < len(elem):
        child = elem[i]
        if child.tag != "include":
            _expand(scene, child, including_dir, depth)
            i += 1
            continue
        name = child.attrib.get("file", "")
        if not name:
            raise _error(scene, "an <include> without a file")
        scene.files += 1
        if scene.files > MAX_INCLUDES:
            raise _error(scene, f"more than {MAX_INCLUDES} included files")
        if depth >= MAX_INCLUDE_DEPTH:
            raise _error(scene, f"includes nested deeper than {MAX_INCLUDE_DEPTH} levels (does a file include itself?)")
        found = _locate(scene, name, [scene.main_dir, including_dir], "included file")
        if found is None:
            raise _error(scene, f"included file {name[:80]!r}: no such file")
        sub = _parse(scene, found, _read(scene, found, "included file"))
        _expand(scene, sub, found.parent, depth + 1)
        elem.remove(child)
        for k, grandchild in enumerate(list(sub)):
            elem.insert(i + k, grandchild)
        i += len(sub)


def _locate(scene: _Scene, name: str, folders: list[Path], what: str) -> Path | None:
    """The file MuJoCo would open for ``name`` (absolute, or the first folder that has it); every
    candidate that exists must be a regular file within the size limit."""
    candidates = [Path(name)] if os.path.isabs(name) else [folder / name for folder in folders]
    first = None
    for candidate in candidates:
        if not os.path.lexists(candidate):
            continue
        try:
            check_regular_file(candidate, max_scene_bytes(), limit_name="MJROTOR_SCENE_MAX_BYTES")
        except FileRefused as exc:
            raise _error(scene, f"{what} {candidate}: {exc.reason}") from None
        first = first or candidate
    return first


# ---------------------------------------------------------------------------------------------
# what the elements ask for


def _check_elements(scene: _Scene, root: ET.Element) -> None:
    for elem in root.iter():
        tag = elem.tag
        if tag == "size":
            _check_size(scene, elem)
        elif tag == "model" and "file" in elem.attrib:
            raise _error(scene, "<model file=...> (another model loaded into the scene) is not supported in a scene")
        elif tag == "hfield":
            _check_hfield(scene, elem)
        elif tag == "texture":
            _check_texture(scene, elem)
        elif tag == "mesh" and "builtin" in elem.attrib:
            values = _numbers(scene, elem, "params")
            if any(not math.isfinite(v) or abs(v) > MAX_BUILTIN_MESH_PARAM for v in values[:2]):
                raise _error(scene, f"<mesh name={elem.attrib.get('name', '')[:40]!r} builtin=...>: params "
                             f"{elem.attrib.get('params', '')[:40]!r}: resolutions up to {MAX_BUILTIN_MESH_PARAM}")
        if tag in ASSET_FILE_ATTRIBUTES:
            for key in ASSET_FILE_ATTRIBUTES[tag]:
                if key in elem.attrib:
                    _asset_file(scene, tag, elem.attrib[key])


def _check_size(scene: _Scene, elem: ET.Element) -> None:
    attrs = elem.attrib
    if "memory" in attrs:
        value = _memory(scene, attrs["memory"])
        if value > max_memory():
            raise _error(scene, f"<size memory={attrs['memory'][:40]!r}>: more than the {max_memory() / 1024**2:,.0f} "
                         "MiB a scene may ask for (MJROTOR_SCENE_MAX_MEMORY raises the limit)")
    for key, limit in (("nuserdata", MAX_USERDATA), ("nkey", MAX_KEYS), ("nstack", MAX_MEMORY_BYTES // 8),
                       ("njmax", 1_000_000), ("nconmax", 1_000_000), *((k, MAX_USER_FIELDS) for k in USER_FIELDS)):
        if key in attrs:
            value = _integer(scene, elem, key)
            if value > limit:
                raise _error(scene, f"<size {key}={attrs[key][:40]!r}>: at most {limit:,}")


def _check_hfield(scene: _Scene, elem: ET.Element) -> None:
    name = elem.attrib.get("name", "")[:40]
    rows = _integer(scene, elem, "nrow") if "nrow" in elem.attrib else 0
    cols = _integer(scene, elem, "ncol") if "ncol" in elem.attrib else 0
    if "file" in elem.attrib:
        found = _asset_file(scene, "hfield", elem.attrib["file"])
        if found is not None:
            rows, cols = _image_or_hfield_size(scene, found)
    if rows * cols > MAX_HFIELD_SAMPLES:
        raise _error(scene, f"<hfield name={name!r}>: {_n(rows)} x {_n(cols)} samples, more than the "
                     f"{MAX_HFIELD_SAMPLES:,} a height field may have")


def _check_texture(scene: _Scene, elem: ET.Element) -> None:
    name = elem.attrib.get("name", "")[:40]
    width = _integer(scene, elem, "width") if "width" in elem.attrib else 0
    height = _integer(scene, elem, "height") if "height" in elem.attrib else 0
    pixels = width * height
    for key in ASSET_FILE_ATTRIBUTES["texture"]:
        if key in elem.attrib:
            found = _asset_file(scene, "texture", elem.attrib[key])
            if found is not None:
                w, h = _image_or_hfield_size(scene, found)
                pixels = max(pixels, w * h)
    if pixels > MAX_TEXTURE_PIXELS:
        raise _error(scene, f"<texture name={name!r}>: {_n(pixels)} pixels, more than the {MAX_TEXTURE_PIXELS:,} "
                     "(4096 x 4096) a texture may have")


def _asset_file(scene: _Scene, tag: str, name: str) -> Path | None:
    key = {"mesh": "meshdir", "skin": "meshdir", "hfield": "assetdir", "texture": "texturedir"}[tag]
    sub = scene.dirs.get(key) or scene.dirs.get("assetdir")
    folders = [scene.main_dir / sub] if sub else []
    return _locate(scene, name, [*folders, scene.main_dir], f"<{tag}> file")


def _image_or_hfield_size(scene: _Scene, path: Path) -> tuple[int, int]:
    """(rows, columns) of a PNG (its header) or of MuJoCo's binary height field (two int32 first)."""
    try:
        head = read_regular_head(path, 24)
    except FileRefused as exc:
        raise _error(scene, f"{path}: {exc.reason}") from None
    if head[:8] == PNG_MAGIC and len(head) >= 24:
        width, height = struct.unpack(">II", head[16:24])
        return height, width
    if path.suffix.lower() != ".png" and len(head) >= 8:
        rows, cols = struct.unpack("<ii", head[:8])
        return max(rows, 0), max(cols, 0)
    return 0, 0


# ---------------------------------------------------------------------------------------------
# counting bodies


def _count(scene: _Scene, elem: ET.Element, times: float) -> None:
    for child in elem:
        tag = child.tag
        inner = times
        if tag == "replicate":
            n = _integer(scene, child, "count") if "count" in child.attrib else 1
            if n > MAX_REPLICATE:
                raise _error(scene, f"<replicate count={child.attrib['count'][:40]!r}>: at most {MAX_REPLICATE:,}")
            inner = times * max(n, 0)
        elif tag in ("composite", "flexcomp"):
            counts = _numbers(scene, child, "count") or [1.0]
            bodies = math.prod(max(c, 1.0) for c in counts)
            scene.bodies += times * bodies
            scene.geoms += times * bodies
        elif tag == "body":
            scene.bodies += times
        elif tag == "geom":
            scene.geoms += times
        if scene.bodies > max_bodies() or scene.geoms > MAX_GEOMS:
            return  # the caller reports it; no need to walk a billion replicas
        _count(scene, child, inner)


# ---------------------------------------------------------------------------------------------
# attribute values


def _integer(scene: _Scene, elem: ET.Element, key: str) -> int:
    raw = elem.attrib[key].strip()
    try:
        value = float(raw)
    except ValueError:
        raise _error(scene, f"<{elem.tag} {key}={raw[:40]!r}>: expected a whole number") from None
    if not math.isfinite(value):
        raise _error(scene, f"<{elem.tag} {key}={raw[:40]!r}>: expected a whole number")
    return int(value)


def _numbers(scene: _Scene, elem: ET.Element, key: str) -> list[float]:
    raw = elem.attrib.get(key, "")
    try:
        return [float(x) for x in raw.split()]
    except ValueError:
        raise _error(scene, f"<{elem.tag} {key}={raw[:40]!r}>: expected numbers") from None


def _memory(scene: _Scene, raw: str) -> float:
    """Bytes of MuJoCo's ``memory`` size: a number with an optional K, M, G, T, P or E (-1: default)."""
    text = raw.strip().upper()
    match = re.fullmatch(r"(-?[0-9]+(?:\.[0-9]*)?)\s*([KMGTPE]?)", text)
    if not match:
        raise _error(scene, f"<size memory={raw[:40]!r}>: expected a size such as 64M")
    value = float(match.group(1)) * MEMORY_UNITS[match.group(2)]
    return 0.0 if value < 0 else value


def _n(x: float) -> str:
    """A count for a message: with thousands separators, or 3 significant digits when huge."""
    if abs(x) < 1e12:
        return f"{x:,.0f}"
    if isinstance(x, int) and abs(x) > 1e300:
        return f"about 10^{len(str(abs(x))) - 1}"
    return f"{x:.3g}"


def _count_text(n: float) -> str:
    """A count the walk may have stopped short of (it stops past the limit): "at least N"."""
    return f"at least {n:,.0f}" if n < 1e15 else f"at least {n:.3g}"


def _error(scene: _Scene, message: str) -> InputError:
    return InputError(f"scene {scene.path}: {message}")
