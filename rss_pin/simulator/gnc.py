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
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, RssPinError

CONTACT_FORCE = 2.0  # N: a sensed force above this is contact (the sensors' noise is not)


class ControllerError(RssPinError, RuntimeError):
    """The user's controller failed, or returned what no thruster can do.

    Attributes:
        t: The run's time of the tick [s].
        reason: What went wrong.
    """

    def __init__(self, t: float, reason: str):
        self._init_args = (t, reason)
        self.t = t
        self.reason = reason
        super().__init__(f"the controller at t = {t:.4f} s: {reason}")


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
    """

    position: np.ndarray
    quaternion: np.ndarray
    twist: np.ndarray
    wrench: np.ndarray
    mass: float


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


def station(offset=(-2.0, 0.0, 0.0), frequency: float = 0.2, damping_ratio: float = 1.0):
    """A controller that holds the chaser's centre at ``offset`` from the target's, in {L}.

    A PD loop on the relative position and velocity (natural frequency ``frequency``, damping
    ratio ``damping_ratio``) against whatever drifts the pair apart (the Clohessy-Wiltshire
    terms of ``orbit``). The target is left free.

    Args:
        offset: The chaser's centre minus the target's [m], (3,).
        frequency: The loop's natural frequency [Hz].
        damping_ratio: Its damping ratio.

    Returns:
        The controller.

    Raises:
        ConfigError: ``offset`` is not three finite numbers, or a gain is not positive.
    """
    try:
        off = np.array(offset, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ConfigError("<controller_args>", "offset", offset, "must be three numbers [m]") from None
    if not np.isfinite(off).all():
        raise ConfigError("<controller_args>", "offset", offset, "must be finite")
    for key, value in (("frequency", frequency), ("damping_ratio", damping_ratio)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0 or not math.isfinite(value):
            raise ConfigError("<controller_args>", key, value, "must be a positive number")
    wn = 2.0 * math.pi * frequency

    def control(t, chaser: SpacecraftState, target: SpacecraftState):
        e = target.position + off - chaser.position
        de = target.twist[:3] - chaser.twist[:3]
        return np.concatenate([chaser.mass * (wn * wn * e + 2.0 * damping_ratio * wn * de), np.zeros(3)]), np.zeros(6)

    return control


BUILT_IN = {"approach": approach, "station": station}


def load_controller(spec: str, args: dict | None = None, path="<config>"):
    """The controller a docking configuration names.

    Args:
        spec: ``package.module:name``, or the name of a built-in (``approach``, ``station``).
        args: Keywords for the named factory (``None``: the name is the controller itself, or a
            built-in factory called with its defaults).
        path: The configuration's file (for the error).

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
    try:
        obj = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(path, "controller", spec, f"cannot be imported: {exc}") from None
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


__all__ = ["ControllerError", "SpacecraftState", "approach", "bounded", "load_controller", "station"]
