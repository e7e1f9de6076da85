"""Expand the platform xacro from Python (no ROS), validate the URDF, and write it.

The geometry of each platform lives in a YAML file beside the xacro macro (``urdf/slide.yaml``,
``urdf/rotary.yaml``). :func:`expand` checks that YAML against :data:`GEOMETRY_KEYS`, so a missing
or bad key is reported by name before xacro sees it, then runs the PyPI ``xacro`` processor and
returns the URDF text. :func:`validate` parses the result with ``yourdfpy``.
"""

from __future__ import annotations

import importlib.resources
import math
import re
from pathlib import Path

import yaml

from ..errors import ModelError

#: Folder holding the xacro macro, the YAML geometries and the generated URDF files.
# the package data rss_pin.urdf: the checkout's urdf/ in an editable install, site-packages in a wheel
URDF_DIR = Path(str(importlib.resources.files("rss_pin.urdf")))
XACRO_TOP = "platform.urdf.xacro"
PLATFORMS = ("slide", "rotary")

_POS = "positive number"
_NUM = "number"
_VEC3 = "list of 3 numbers"
#: Required keys of a geometry file and what each must hold.
GEOMETRY_KEYS = {
    "name": "name",
    "aux.type": "'prismatic' or 'revolute'",
    "aux.axis": _VEC3,
    "aux.effort": _POS,
    "carriage.height": _NUM,
    "carriage.mass": _POS,
    "carriage.size": _VEC3,
    "hexapod.base_radius": _POS,
    "hexapod.base_half_angle_deg": _POS,
    "hexapod.top_radius": _POS,
    "hexapod.top_half_angle_deg": _POS,
    "hexapod.neutral_height": _POS,
    "hexapod.leg_length_min": _POS,
    "hexapod.leg_length_max": _POS,
    "hexapod.leg_velocity": _POS,
    "hexapod.leg_effort": _POS,
    "hexapod.universal_cone_deg": _POS,
    "hexapod.spherical_cone_deg": _POS,
    "hexapod.yaw_limit_deg": _POS,
    "hexapod.cylinder.mass": _POS,
    "hexapod.cylinder.radius": _POS,
    "hexapod.rod.mass": _POS,
    "hexapod.rod.radius": _POS,
    "plate.mass": _POS,
    "plate.size": _VEC3,
    "sensor.xyz": _VEC3,
    "sensor.rpy_deg": _VEC3,
    "sensor.mass": _POS,
    "mount.xyz": _VEC3,
    "mount.rpy_deg": _VEC3,
}
_AUX_KEYS = {
    "prismatic": {"aux.lower": _NUM, "aux.upper": _NUM, "aux.velocity": _POS},
    "revolute": {"aux.lower_deg": _NUM, "aux.upper_deg": _NUM, "aux.velocity_deg": _POS},
}
#: Keys that hold lengths [m], and the largest that a hexapod of this kind (a lab motion simulator
#: on a 6 m track) has: beyond it the number is likely in millimetres.
LENGTH_KEYS = ("aux.lower", "aux.upper", "carriage.height", "carriage.size", "hexapod.base_radius",
               "hexapod.top_radius", "hexapod.neutral_height", "hexapod.leg_length_min", "hexapod.leg_length_max",
               "hexapod.cylinder.radius", "hexapod.rod.radius", "plate.size", "sensor.xyz", "mount.xyz")
LENGTH_MAX = 20.0


def _leaves(doc, prefix: str = ""):
    """The dotted keys of a mapping's leaves."""
    for k, v in doc.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _leaves(v, key + ".")
        else:
            yield key


def _lookup(doc, dotted: str):
    node = doc
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check(path: Path, key: str, kind: str, value) -> None:
    ok = {
        _NUM: _is_number(value),
        _POS: _is_number(value) and value > 0,
        _VEC3: isinstance(value, list) and len(value) == 3 and all(map(_is_number, value)),
        "name": isinstance(value, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", value or ""),
        "'prismatic' or 'revolute'": value in ("prismatic", "revolute"),
    }[kind]
    if not ok:
        raise ModelError(path, key, f"must be a {kind}, got {value!r}")


def load_geometry(path) -> dict:
    """Read and check a YAML geometry file.

    Args:
        path: The YAML file.

    Returns:
        The geometry, every key checked.

    Raises:
        ModelError: A key is missing, unknown or wrong, or a length no hexapod of this kind has (over
            20 m: likely millimetres); the file, the line or the key named.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelError(path, "file", exc.strerror or str(exc)) from None
    except UnicodeDecodeError:
        raise ModelError(path, "file", "not UTF-8 text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "yaml"
        raise ModelError(path, where, f"not valid YAML: {getattr(exc, 'problem', exc)}") from exc
    if not isinstance(doc, dict):
        raise ModelError(path, "top level", "must be a mapping of keys")
    keys = dict(GEOMETRY_KEYS)
    try:
        keys.update(_AUX_KEYS.get(_lookup(doc, "aux.type"), {}))
    except KeyError:
        pass
    for key in _leaves(doc):
        if key not in keys:  # a misspelt key would otherwise be ignored, its value never used
            near = [k for k in keys if k.rsplit(".", 1)[0] == key.rsplit(".", 1)[0]] or list(keys)
            raise ModelError(path, key, f"unknown key; expected one of {', '.join(near)}")
    for key, kind in keys.items():
        try:
            value = _lookup(doc, key)
        except KeyError:
            raise ModelError(path, key, "missing") from None
        _check(path, key, kind, value)
        if key in LENGTH_KEYS and max(abs(x) for x in (value if isinstance(value, list) else [value])) > LENGTH_MAX:
            raise ModelError(path, key, f"{value} m: no hexapod of this kind has a length over {LENGTH_MAX:g} m: "
                                        "is it in millimetres? (lengths are read in metres)")
    h = doc["hexapod"]
    stroke = h["leg_length_max"] - h["leg_length_min"]
    if stroke <= 0:
        raise ModelError(path, "hexapod.leg_length_max",
                         f"{h['leg_length_max']} must exceed leg_length_min {h['leg_length_min']}")
    for key in ("universal_cone_deg", "spherical_cone_deg", "yaw_limit_deg"):
        if not h[key] < 90:
            raise ModelError(path, f"hexapod.{key}", f"{h[key]} must be below 90 degrees")
    lo_key, hi_key = ("aux.lower", "aux.upper") if doc["aux"]["type"] == "prismatic" else (
        "aux.lower_deg", "aux.upper_deg")
    if not _lookup(doc, lo_key) < _lookup(doc, hi_key):
        raise ModelError(path, hi_key, f"must exceed {lo_key}")
    return doc


_BANNER = re.compile(r"<!-- =+ -->\s*<!-- \|.*?\| -->\s*<!-- \|.*?\| -->\s*<!-- =+ -->\s*", re.S)


def expand(geometry) -> str:
    """The URDF of a platform described by a YAML geometry, through the xacro macro.

    Args:
        geometry: A YAML geometry file, or a shipped platform's name.

    Returns:
        The URDF text.

    Raises:
        ModelError: The geometry is wrong, or xacro fails (the file named).
    """
    import xacro

    path = geometry_path(geometry)
    doc = load_geometry(path)
    try:
        xml = xacro.process_file(
            str(URDF_DIR / XACRO_TOP),
            mappings={"name": doc["name"], "geometry": str(path.resolve())},
        ).toprettyxml(indent="  ")
    except Exception as exc:  # xacro raises its own XacroException and plain errors
        raise ModelError(path, "xacro", str(exc)) from exc
    header = (
        "<!-- Generated by rss_pin.platform.urdf.expand from urdf/platform.urdf.xacro with "
        f"{path.name}: do not edit, run `rss-pin urdf` -->\n"
    )
    xml = _BANNER.sub("", xml, count=1)
    return xml.replace("?>\n", "?>\n" + header, 1)


def geometry_path(geometry) -> Path:
    """The geometry file of a platform.

    Args:
        geometry: A shipped platform's name, or a path.

    Returns:
        ``urdf/NAME.yaml`` for a name, else the path.
    """
    if isinstance(geometry, str) and geometry in PLATFORMS:
        return URDF_DIR / f"{geometry}.yaml"
    return Path(geometry)


def validate(urdf_text: str, source="<urdf>") -> None:
    """Parse a URDF with ``yourdfpy`` and run its own validation.

    Args:
        urdf_text: The URDF.
        source: Where it came from, for errors.

    Raises:
        ModelError: The URDF does not parse or does not validate.
    """
    import io

    import yourdfpy

    try:
        robot = yourdfpy.URDF.load(io.StringIO(urdf_text), build_scene_graph=False,
                                   load_meshes=False)
    except Exception as exc:
        raise ModelError(source, "urdf", f"yourdfpy cannot parse it: {exc}") from exc
    if not robot.validate():
        raise ModelError(source, "urdf", "yourdfpy validation failed")


def write_all(out_dir: Path = URDF_DIR) -> list[Path]:
    """Expand, validate and write ``NAME.urdf`` for every shipped platform.

    Args:
        out_dir: The folder.

    Returns:
        The paths written.

    Raises:
        ModelError: A platform's URDF does not validate.
    """
    paths = []
    for name in PLATFORMS:
        text = expand(name)
        validate(text, f"{name}.urdf")
        out = Path(out_dir) / f"{name}.urdf"
        out.write_text(text)
        paths.append(out)
    return paths
