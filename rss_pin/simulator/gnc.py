r"""The user's guidance and control in the docking loop: the controller interface, its checks, and
two built-in controllers that serve as examples and tests.

A controller is any callable ``controller(t, chaser, target)`` called once a tick (after the
sensors are read, before the spacecraft advance). Each argument is a :class:`SpacecraftState`. It
returns ``(wrench_chaser, wrench_target)``, each ``[f; tau]`` in {L} at the centre of mass [N, N m]:
the thrusters' and the attitude control's, held over the tick beside the contact. Each is bounded
by its spacecraft's ``max_force`` and ``max_torque`` (the force's and the torque's norms, scaled
down along their own direction). A controller that raises, or returns anything but two sets of six
finite numbers, stops the run with the reason (:class:`ControllerError`).

In a docking YAML, ``controller: package.module:name`` names one (``approach`` and ``station``
are this module's); with ``controller_args`` the name is a factory, called once with them as
keywords, that returns the controller.
"""

from __future__ import annotations

import importlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, RssPinError

CONTACT_FORCE = 2.0  # N: a sensed force above this is contact (the sensors' noise is not)


class ControllerError(RssPinError, RuntimeError):
    """The user's controller failed, or returned what no thruster can do.

    What the controller raised is this error's ``__cause__``, with its traceback into the user's
    code; a run that it stopped keeps its log up to that tick in ``log``.

    Attributes:
        t: The run's time of the tick [s].
        reason: What went wrong.
        tick: The tick's index in the run (``None``: not told).
        controller: The controller's name (``None``: not told).
        log: The run's :class:`~rss_pin.simulator.summary.DockLog` up to the tick (``None``: none).
    """

    def __init__(self, t: float, reason: str, tick: int | None = None, controller: str | None = None):
        self._init_args = (t, reason, tick, controller)
        self.t = t
        self.reason = reason
        self.tick = tick
        self.controller = controller
        self.log = None
        who = "the controller" if controller is None else f"the controller {controller}"
        at = f"t = {t:.4f} s" if tick is None else f"tick {tick}, t = {t:.4f} s"
        super().__init__(f"{who} at {at}: {reason}")


def controller_name(controller, spec: str | None = None) -> str:
    """How a run names its controller: the configuration's ``controller``, else the callable's own.

    Args:
        controller: The callable.
        spec: The configuration's name for it (``None``: none).

    Returns:
        ``spec``, or the callable's ``module:qualname`` (its type's for an object that is called).
    """
    if spec:
        return str(spec)
    named = controller if hasattr(controller, "__qualname__") else type(controller)
    return f"{getattr(named, '__module__', '?')}:{getattr(named, '__qualname__', repr(named))}"


@dataclass(frozen=True)
class Ports:
    """The docking ports as the lab's geometry places them: the chaser's probe tip against the
    target's face, in the target's body axes with the face's point as origin.

    Attributes:
        position: The probe's tip from the face's point, in the target's body axes [m], (3,).
        quaternion: The chaser's attitude in the target's body axes, ``[w, x, y, z]``, (4,).
        range: The tip's distance from the face's plane, along its outward normal [m]: positive
            apart, negative in contact (the penetration).
        closing_rate: The rate at which the range closes [m/s] (positive closing).
        normal: The face's outward normal in {L}, (3,): the chaser pushes the target along minus it.
    """

    position: np.ndarray
    quaternion: np.ndarray
    range: float
    closing_rate: float
    normal: np.ndarray


def ports_of(geo, chaser, target) -> Ports:
    """The ports' relative pose and range for two bodies (:class:`Ports`).

    Args:
        geo: The contact geometry (:class:`~rss_pin.simulator.contact.PairGeometry`).
        chaser: The chaser's :class:`~rss_pin.simulator.bodies.Body`.
        target: The target's.

    Returns:
        The ports.
    """
    from .. import _kernels as _k

    cs = geo.state(chaser, target)
    Rt = target.R
    tip = chaser.c + chaser.R @ geo.tip
    q = np.empty(4)
    _k.quaternion_wxyz(np.ascontiguousarray(Rt.T @ chaser.R), q)
    return Ports(Rt.T @ (tip - (target.c + Rt @ geo.face)), q, float(-cs.d), float(cs.dd), Rt @ geo.normal)


@dataclass(frozen=True)
class SpacecraftState:
    """One spacecraft as its controller sees it, all in {L}.

    Attributes:
        position: The centre of mass [m], (3,).
        quaternion: The attitude, ``[w, x, y, z]``, (4,).
        twist: ``[v; w]`` of the centre of mass [m/s, rad/s], (6,).
        wrench: The sensed external wrench it received this tick, ``[f; tau]`` at the centre of
            mass [N, N m], (6,).
        mass: Its mass [kg].
        ports: The docking ports' relative pose and the range to contact (:class:`Ports`), the
            same for both spacecraft (``None``: not given).
    """

    position: np.ndarray
    quaternion: np.ndarray
    twist: np.ndarray
    wrench: np.ndarray
    mass: float
    ports: Ports | None = None


def bounded(wrench, max_force: float, max_torque: float, side: str, t: float) -> np.ndarray:
    """A controller's wrench for one spacecraft, checked and bounded.

    Args:
        wrench: What the controller returned for it.
        max_force: The norm the force may reach [N].
        max_torque: The norm the torque may reach [N m].
        side: ``"chaser"`` or ``"target"`` (for the error).
        t: The tick's time [s] (for the error).

    Returns:
        ``[f; tau]`` (6,), each part scaled down along its direction to its bound.

    Raises:
        ControllerError: ``wrench`` is not six finite numbers.
    """
    try:
        w = np.array(wrench, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ControllerError(t, f"the {side}'s wrench {wrench!r} is not six numbers") from None
    if w.shape != (6,):
        raise ControllerError(t, f"the {side}'s wrench has {w.size} numbers, not six ([f; tau])")
    if not np.isfinite(w).all():
        raise ControllerError(t, f"the {side}'s wrench {w.tolist()} is not finite")
    for part, limit in ((slice(0, 3), max_force), (slice(3, 6), max_torque)):
        norm = float(np.linalg.norm(w[part]))
        if norm > limit:
            w[part] *= limit / norm
    return w


def approach(speed: float = 0.02, gain: float = 2.0):
    """A controller that flies the chaser at ``speed`` towards the target along lab x.

    A proportional loop on the relative velocity (the chaser's minus the target's) holds ``speed``
    along +x and zero across it; at first contact (a sensed force above :data:`CONTACT_FORCE`) it
    cuts the thrust for good. The target is left free.

    Args:
        speed: The closing speed [m/s].
        gain: The velocity loop's bandwidth [1/s].

    Returns:
        The controller.

    Raises:
        ConfigError: ``speed`` or ``gain`` is not a finite number, or ``gain`` is not positive.
    """
    for key, value in (("speed", speed), ("gain", gain)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ConfigError("<controller_args>", key, value, "must be a finite number")
    if gain <= 0:
        raise ConfigError("<controller_args>", "gain", gain, "must be positive")
    want = np.array([float(speed), 0.0, 0.0])
    state = {"touched": False}

    def control(t, chaser: SpacecraftState, target: SpacecraftState):
        if np.linalg.norm(chaser.wrench[:3]) > CONTACT_FORCE:
            state["touched"] = True
        if state["touched"]:
            return np.zeros(6), np.zeros(6)
        rel = chaser.twist[:3] - target.twist[:3]
        return np.concatenate([chaser.mass * gain * (want - rel), np.zeros(3)]), np.zeros(6)

    return control


def station(offset=None, standoff: float = 0.05, frequency: float = 0.2, damping_ratio: float = 1.0):
    """A controller that holds the chaser at a standoff from the target's docking port, or at a
    fixed offset from its centre.

    A PD loop (natural frequency ``frequency``, damping ratio ``damping_ratio``) against whatever
    drifts the pair apart (the Clohessy-Wiltshire terms of ``orbit``). Without ``offset`` it holds
    the probe's tip ``standoff`` in front of the face, on the face's axis, from the lab's geometry
    (:class:`Ports`); with it, the chaser's centre at ``offset`` from the target's. The target is
    left free.

    Args:
        offset: The chaser's centre minus the target's [m], (3,) (``None``: from the ports).
        standoff: The range to contact to hold [m] (without ``offset``).
        frequency: The loop's natural frequency [Hz].
        damping_ratio: Its damping ratio.

    Returns:
        The controller.

    Raises:
        ConfigError: ``offset`` is not three finite numbers, ``standoff`` is not a positive number,
            or a gain is not positive.
    """
    off = None
    if offset is not None:
        try:
            off = np.array(offset, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise ConfigError("<controller_args>", "offset", offset, "must be three numbers [m]") from None
        if not np.isfinite(off).all():
            raise ConfigError("<controller_args>", "offset", offset, "must be finite")
    for key, value in (("standoff", standoff), ("frequency", frequency), ("damping_ratio", damping_ratio)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0 or not math.isfinite(value):
            raise ConfigError("<controller_args>", key, value, "must be a positive number")
    wn = 2.0 * math.pi * frequency

    def control(t, chaser: SpacecraftState, target: SpacecraftState):
        de = target.twist[:3] - chaser.twist[:3]
        if off is not None:
            e = target.position + off - chaser.position
        else:
            p = chaser.ports
            if p is None:
                raise ControllerError(t, "station without an offset needs the ports (SpacecraftState.ports)")
            # in {L}: along the face's inward normal by the range beyond the standoff, across it
            # back onto the face's axis (the tip's offset in the face's plane)
            n = p.normal
            Rt = _rotation(target.quaternion)
            lateral = Rt @ p.position
            lateral = lateral - (lateral @ n) * n
            e = -n * (p.range - standoff) - lateral
        return np.concatenate([chaser.mass * (wn * wn * e + 2.0 * damping_ratio * wn * de), np.zeros(3)]), np.zeros(6)

    return control


def _rotation(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion ``[w, x, y, z]``."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


BUILT_IN = {"approach": approach, "station": station}


def _config_folder(path) -> str | None:
    """The folder of a configuration file (``None``: not a file, such as ``<config>``)."""
    if not isinstance(path, str | Path) or str(path).startswith("<"):
        return None
    p = Path(path)
    return str(p.resolve().parent) if p.is_file() else None


def load_controller(spec: str, args: dict | None = None, path="<config>"):
    """The controller a docking configuration names.

    ``package.module:name`` is imported from the configuration file's folder first (put at the
    front of ``sys.path``, as a script's folder is), then from the Python path.

    Args:
        spec: ``package.module:name``, or the name of a built-in (``approach``, ``station``).
        args: Keywords for the named factory (``None``: the name is the controller itself, or a
            built-in factory called with its defaults).
        path: The configuration's file (its folder is searched first; named in the errors).

    Returns:
        The controller, a callable ``(t, chaser, target) -> (wrench_chaser, wrench_target)``.

    Raises:
        ConfigError: The name cannot be imported, is not callable, or its factory refuses ``args``.
    """
    if not isinstance(spec, str):
        raise ConfigError(path, "controller", spec, "must be package.module:name or a built-in name")
    if spec in BUILT_IN:
        try:
            return BUILT_IN[spec](**(args or {}))
        except ConfigError as exc:  # (the factory's own check, named as the file's key)
            raise ConfigError(path, f"controller_args.{exc.key}", exc.value, exc.message) from None
        except TypeError as exc:
            raise ConfigError(path, "controller_args", args, f"refused by {spec}: {exc}") from None
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ConfigError(path, "controller", spec,
                          f"must be package.module:name or one of {', '.join(BUILT_IN)}")
    folder = _config_folder(path)
    if folder is not None and folder not in sys.path:  # (a module beside the YAML, as beside a script)
        sys.path.insert(0, folder)
    try:
        obj = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        where = (f"the configuration's folder {folder}, then " if folder is not None else "") + \
            "the Python path (PYTHONPATH and the installed packages)"
        raise ConfigError(path, "controller", spec, f"cannot be imported: {exc} (looked in {where})") from None
    if not callable(obj):
        raise ConfigError(path, "controller", spec, "is not callable")
    if args is None:
        return obj
    try:
        out = obj(**args)
    except TypeError as exc:
        raise ConfigError(path, "controller_args", args, f"refused by {spec}: {exc}") from None
    if not callable(out):
        raise ConfigError(path, "controller", spec, "with controller_args must return a callable controller")
    return out


__all__ = ["ControllerError", "Ports", "SpacecraftState", "approach", "bounded", "controller_name", "load_controller",
           "ports_of", "station"]
