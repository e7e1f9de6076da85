r"""The lab layout: where both platforms stand in the lab frame {L}, and the hardware on each sensor.

The layout (``urdf/lab.yaml``) places each platform's world frame {0} in {L} and describes, for each
side, the rigid hardware fixed to its force/torque sensor {S} (the chaser's UR20-like arm and probe,
the target's boom and plate), the contact geometry in {S} (the probe's tip; the target's face: a
point, its outward normal and half size) and where the simulated spacecraft's centre of mass sits
in {S}. :func:`load_lab` checks every key and raises :class:`~rss_pin.errors.ConfigError` naming the
one at fault.

Frames of a side: {L} lab; {0} the platform's world (``base``); {P} its top plate; {S} its sensor;
{B} the simulated spacecraft's body frame: origin at its centre of mass, axes those of {S}
(``T_SB = (I, spacecraft_com)``). So the plate's pose that carries the spacecraft is
``T_LP = T_LB T_SB^-1 T_PS^-1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import ConfigError
from ..io import read_yaml
from ..platform.model import Platform, load_platform
from ..platform.urdf import URDF_DIR
from ..spatial import cross, rpy_to_matrix
from ..zerog.payload import PayloadInertia

LAB_YAML = URDF_DIR / "lab.yaml"
SIDES = ("chaser", "target")


@dataclass(frozen=True, eq=False)
class Solid:
    """A piece of mounted hardware as drawn (:mod:`rss_pin.viz`): ``kind`` ``"box"`` (``size``: its
    three sides) or ``"cylinder"`` (``size``: radius and length, along the placement's z axis),
    centred on ``placement`` in {S}."""

    name: str
    kind: str
    placement: pin.SE3
    size: tuple


@dataclass(eq=False)
class Side:
    """One side of the lab: a platform, its place in {L}, its hardware and contact geometry.

    Attributes:
        name: ``"chaser"`` or ``"target"``.
        platform: The :class:`~rss_pin.platform.model.Platform` that carries it.
        T_L0: ``pin.SE3`` of the platform's {0} in {L}.
        hardware: Mass properties of everything fixed to the sensor, in {S}.
        com_S: The simulated spacecraft's centre of mass in {S} [m].
        point_S: Contact point in {S}: the probe tip (chaser) or the face point (target) [m].
        normal_S: Outward face normal in {S} (target; zero for the chaser).
        half_size: Half side of the face [m] (target).
        counts_per_unit, zero_offset: ``(7,)`` encoder scale [counts/m or counts/rad] and zero, aux first.
        solids: The hardware's shapes, as drawn (:class:`Solid`, in {S}).
    """

    name: str
    platform: Platform
    T_L0: pin.SE3
    hardware: PayloadInertia
    com_S: np.ndarray
    point_S: np.ndarray
    normal_S: np.ndarray
    half_size: float
    counts_per_unit: np.ndarray
    zero_offset: np.ndarray
    solids: tuple = ()

    @property
    def T_PB(self) -> pin.SE3:
        """The spacecraft's body frame {B} in {P}."""
        return self.platform.sensor_placement * pin.SE3(np.eye(3), self.com_S)

    def counts(self, joints) -> np.ndarray:
        """The encoder counts of joint values.

        Args:
            joints: ``[aux, l1..l6]`` [m or rad, m].

        Returns:
            The counts (7,) as int64.
        """
        return _k.to_counts(np.asarray(joints, float).reshape(7), self.zero_offset, self.counts_per_unit)

    def joints(self, counts) -> np.ndarray:
        """The joint values of encoder counts: the inverse of :meth:`counts`.

        Args:
            counts: The counts (7,).

        Returns:
            ``[aux, l1..l6]`` [m or rad, m].
        """
        return _k.from_counts(np.asarray(counts, float).reshape(7), self.zero_offset, self.counts_per_unit)


@dataclass(eq=False)
class Lab:
    """The layout: both sides and the file it came from."""

    chaser: Side
    target: Side
    source: Path

    def side(self, name: str) -> Side:
        """A side by its role.

        Args:
            name: ``"chaser"`` or ``"target"``.

        Returns:
            The side.
        """
        return self.chaser if name == "chaser" else self.target


def _get(doc, key: str, path, where: str, kind=None):
    full = f"{where}.{key}" if where else key
    if not isinstance(doc, dict) or key not in doc:
        raise ConfigError(path, full, None, "missing")
    value = doc[key]
    if kind is not None and not isinstance(value, kind):
        raise ConfigError(path, full, value, f"must be {getattr(kind, '__name__', kind)}")
    return value


def _vector(doc, key, path, where, n: int) -> np.ndarray:
    value = _get(doc, key, path, where)
    full = f"{where}.{key}"
    ok = isinstance(value, list) and len(value) == n and all(
        isinstance(x, int | float) and not isinstance(x, bool) for x in value)
    if not ok or not np.isfinite(np.asarray(value, float)).all():
        raise ConfigError(path, full, value, f"must be a list of {n} finite numbers")
    return np.asarray(value, float)


def _positive(doc, key, path, where) -> float:
    value = _get(doc, key, path, where)
    if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
        raise ConfigError(path, f"{where}.{key}", value, "must be a positive number")
    return float(value)


def _no_extra(doc, allowed, path, where):
    for key in doc:
        if key not in allowed:
            raise ConfigError(path, f"{where}.{key}", doc[key], f"unknown key; expected one of {', '.join(allowed)}")


def _rod_frame(a, b) -> pin.SE3:
    """The rod from ``a`` to ``b``: its centre, z along it."""
    axis = b - a
    z = axis / float(np.linalg.norm(axis))
    x = cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return pin.SE3(np.column_stack([x, cross(z, x), z]), 0.5 * (a + b))


def _rod(m, a, b, r) -> pin.Inertia:
    """A solid rod of mass ``m`` from ``a`` to ``b`` (radius ``r``), about its own centre."""
    L = float(np.linalg.norm(b - a))
    Rr = _rod_frame(a, b).rotation
    It = m * (3 * r * r + L * L) / 12.0
    I_local = np.diag([It, It, m * r * r / 2.0])
    return pin.Inertia(m, 0.5 * (a + b), Rr @ I_local @ Rr.T)


def _hardware(items, platform: Platform, path, where) -> tuple[PayloadInertia, tuple]:
    """The hardware's mass properties in {S}, and its shapes (:class:`Solid`)."""
    from ..zerog.synthetic import ur20_payload, ur20_solids

    if not isinstance(items, list) or not items:
        raise ConfigError(path, where, items, "must be a non-empty list of bodies")
    total = pin.Inertia.Zero()
    solids = []
    for k, it in enumerate(items):
        w = f"{where}[{k}]"
        shape = _get(it, "shape", path, w, str)
        name = str(it.get("name", f"{shape}{k}")) if isinstance(it, dict) else f"{shape}{k}"
        if shape == "ur20":
            _no_extra(it, ("name", "shape"), path, w)
            arm = ur20_payload(platform)
            total += pin.Inertia(arm.mass, arm.com, arm.inertia)
            solids += [Solid(f"{name}_{part}", "cylinder", M, (r, L)) for part, M, r, L in ur20_solids(platform)]
        elif shape == "rod":
            _no_extra(it, ("name", "shape", "mass", "from", "to", "radius"), path, w)
            a, b = _vector(it, "from", path, w, 3), _vector(it, "to", path, w, 3)
            if np.linalg.norm(b - a) <= 0:
                raise ConfigError(path, f"{w}.to", it["to"], "must differ from 'from'")
            r = _positive(it, "radius", path, w)
            total += _rod(_positive(it, "mass", path, w), a, b, r)
            solids.append(Solid(name, "cylinder", _rod_frame(a, b), (r, float(np.linalg.norm(b - a)))))
        elif shape == "box":
            _no_extra(it, ("name", "shape", "mass", "centre", "size"), path, w)
            m, c, s = _positive(it, "mass", path, w), _vector(it, "centre", path, w, 3), _vector(it, "size", path, w, 3)
            if (s <= 0).any():
                raise ConfigError(path, f"{w}.size", it["size"], "every side must be positive")
            I_box = m / 12.0 * np.diag([s[1] ** 2 + s[2] ** 2, s[0] ** 2 + s[2] ** 2, s[0] ** 2 + s[1] ** 2])
            total += pin.Inertia(m, c, I_box)
            solids.append(Solid(name, "box", pin.SE3(np.eye(3), c), tuple(float(x) for x in s)))
        else:
            raise ConfigError(path, f"{w}.shape", shape, "must be one of ur20, rod, box")
    return PayloadInertia(total.mass, total.lever, total.inertia), tuple(solids)


def load_lab(path=None) -> Lab:
    """Read and check a lab layout.

    Args:
        path: The layout YAML (default: the shipped ``urdf/lab.yaml``).

    Returns:
        The layout, with both platforms loaded.

    Raises:
        ConfigError: A key is missing, unknown or wrong (the file, the key and the value named), or
            the file cannot be read or parsed.
        ModelError: A platform's model is wrong.
    """
    path = Path(path) if path is not None else LAB_YAML
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError(path, "(top)", doc, "must be a mapping")
    _no_extra(doc, ("platforms", "chaser", "target"), path, "")
    plats = _get(doc, "platforms", path, "", dict)
    sides = {}
    for name in SIDES:
        s = _get(doc, name, path, "", dict)
        allowed = ("platform", "hardware", "probe_tip", "spacecraft_com") if name == "chaser" else (
            "platform", "hardware", "face", "spacecraft_com")
        _no_extra(s, allowed, path, name)
        pname = _get(s, "platform", path, name, str)
        if pname not in plats:
            raise ConfigError(path, f"{name}.platform", pname, f"not under platforms ({', '.join(plats)})")
        pd = plats[pname]
        w = f"platforms.{pname}"
        _no_extra(pd, ("base", "counts_per_unit", "zero_offset"), path, w)
        base = _get(pd, "base", path, w, dict)
        _no_extra(base, ("xyz", "rpy_deg"), path, f"{w}.base")
        xyz = _vector(base, "xyz", path, f"{w}.base", 3)
        rpy = np.radians(_vector(base, "rpy_deg", path, f"{w}.base", 3))
        cpu = _vector(pd, "counts_per_unit", path, w, 7)
        if (cpu <= 0).any():
            raise ConfigError(path, f"{w}.counts_per_unit", pd["counts_per_unit"], "every entry must be positive")
        zero = _vector(pd, "zero_offset", path, w, 7)
        try:
            platform = load_platform(pname)
        except Exception as exc:
            raise ConfigError(path, f"{name}.platform", pname, str(exc)) from None
        hw, solids = _hardware(_get(s, "hardware", path, name), platform, path, f"{name}.hardware")
        com = _vector(s, "spacecraft_com", path, name, 3)
        if name == "chaser":
            point, normal, half = _vector(s, "probe_tip", path, name, 3), np.zeros(3), 0.0
        else:
            face = _get(s, "face", path, name, dict)
            _no_extra(face, ("point", "normal", "half_size"), path, f"{name}.face")
            point = _vector(face, "point", path, f"{name}.face", 3)
            normal = _vector(face, "normal", path, f"{name}.face", 3)
            if not np.linalg.norm(normal) > 0:
                raise ConfigError(path, f"{name}.face.normal", face["normal"], "must not be zero")
            normal = normal / np.linalg.norm(normal)
            half = _positive(face, "half_size", path, f"{name}.face")
        sides[name] = Side(name, platform, pin.SE3(rpy_to_matrix(*rpy), xyz), hw, com, point, normal, half, cpu, zero,
                           solids)
    if sides["chaser"].platform.name == sides["target"].platform.name:
        raise ConfigError(path, "target.platform", sides["target"].platform.name, "both sides on one platform")
    return Lab(sides["chaser"], sides["target"], path)
