"""The paper's test motions (Sections II-A to II-C, Figs. 3-10), for either platform.

A :class:`Scenario` says where the run starts (aux position, hexapod offset), for how long, and
what is commanded each tick: a payload twist (``kind="twist"``: ``[v; w]`` of {P} in {0}) or an
external wrench on the spacecraft (``kind="wrench"``: ``[f; tau]`` at its centre of mass, {0}).
On the rotary platform the aux-aligned coordinate is yaw: what moves along x on the slide turns
about z on the rotary.

====================== ============================================================================
``impulse``            aux moved away from neutral (2/3 of its range: +2.0 m on the slide), hexapod
                       neutral, zero command; the strategy takes over at t = 0 (Figs. 3, 7)
``const-velocity``     constant payload velocity along the aux axis, to the end of the range (Figs. 4, 8)
``const-acceleration`` constant acceleration from rest, to the end of the range (Fig. 4)
``sweep-y``            aux offset, payload swept in y beyond the upper and lower limits (Figs. 5, 9)
``sweep-z``            the same in z
``approach``           a scripted, reproducible spacecraft approach through the full range, with
                       lateral, vertical and attitude motion (Figs. 6, 10)
``file``               a twist (``t,vx,vy,vz,wx,wy,wz``) or wrench (``t,fx,fy,fz,tx,ty,tz``) CSV, {0}
====================== ============================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ChoiceError, InputFileError
from ..io import read_header, read_table
from ..platform.model import Platform
from ..spatial import in_range

SCENARIOS = ("impulse", "const-velocity", "const-acceleration", "sweep-y", "sweep-z", "approach")
#: what each scenario does, in one line (``rss-pin simulate --help``; the table above says more)
SCENARIO_LINES = {
    "impulse": "the aux starts 2/3 of its range from neutral, nothing commanded: the strategy recentres it",
    "const-velocity": "a constant payload velocity along the aux axis, to the end of its range",
    "const-acceleration": "a constant acceleration from rest along the aux axis, to the end of its range",
    "sweep-y": "the payload swept in y beyond the workspace's limits, the aux offset",
    "sweep-z": "the payload swept in z beyond the workspace's limits, the aux offset",
    "approach": "a scripted spacecraft approach through the full range, with lateral, vertical and attitude motion",
    "file": "the twist or wrench of --twist-file or --wrench-file",
}
TWIST_COLUMNS = ("t", "vx", "vy", "vz", "wx", "wy", "wz")
WRENCH_COLUMNS = ("t", "fx", "fy", "fz", "tx", "ty", "tz")


@dataclass
class Scenario:
    """A test motion: start state, duration [s], and ``command(t) -> (6,)``."""

    name: str
    duration: float
    command: Callable[[float], np.ndarray]
    kind: str = "twist"
    aux0: float = 0.0
    offset0: tuple = (0.0,) * 6
    reach: str = "axis"  # which payload coordinate the run's reach is measured on: axis, y or z


def _axis_twist(P: Platform, value: float) -> np.ndarray:
    t = np.zeros(6)
    if P.aux.kind == "prismatic":
        t[:3] = value * P.aux.axis
    else:
        t[3:] = value * P.aux.axis
    return t


def _triangle(t: float, period: float, speed: float) -> float:
    """+speed for a quarter period, -speed for half, +speed for the last quarter."""
    ph = (t / period) % 1.0
    return speed if ph < 0.25 or ph >= 0.75 else -speed


def _given(duration) -> float | None:
    """The duration asked for [s], checked positive and finite (``None``: the scenario's own; a zero
    is an error, not the default)."""
    return None if duration is None else in_range(duration, "duration", 0.0, None, open_lower=True)


def make_scenario(name: str, platform: Platform, duration: float | None = None, path=None) -> Scenario:
    """A scenario by name.

    Args:
        name: One of :data:`SCENARIOS`, or ``"file"``.
        platform: The platform it is for (not needed by ``"file"``).
        duration: Its length [s] (default: the scenario's own).
        path: The CSV file of ``"file"``.

    Returns:
        The scenario.

    Raises:
        ChoiceError: The name is unknown, or ``"file"`` has no path.
        OutOfRangeError: ``duration`` is not positive.
        InputFileError: The CSV file is wrong (the line and the column named).
    """
    if name == "file":
        if path is None:
            raise ChoiceError("scenario", "file (without a CSV path)", SCENARIOS + ("file PATH",))
        return scenario_from_file(path, duration)
    P = platform
    slide = P.aux.kind == "prismatic"
    off_aux = 2.0 / 3.0 * P.aux.upper
    if name == "impulse":
        return Scenario(name, _given(duration) or 15.0, lambda t: np.zeros(6), aux0=off_aux)
    if name == "const-velocity":
        v = 0.2 if slide else 0.25
        return Scenario(name, _given(duration) or (27.0 if slide else 34.0), lambda t: _axis_twist(P, v))
    if name == "const-acceleration":
        a = 0.04 if slide else 0.015
        return Scenario(name, _given(duration) or (17.0 if slide else 34.0), lambda t: _axis_twist(P, a * t))
    if name in ("sweep-y", "sweep-z"):
        # amplitudes beyond the hexapod's reach: the run saturates at both ends
        k, v, amp = (1, 0.2, 1.6) if name == "sweep-y" else (2, 0.1, 0.8)
        period = 4 * amp / v

        def cmd(t, k=k, v=v, period=period):
            out = np.zeros(6)
            out[k] = _triangle(t, period, v)
            return out

        return Scenario(name, _given(duration) or period, cmd, aux0=off_aux, reach=name[-1])
    if name == "approach":
        # the aux-aligned coordinate goes A sin(w t): out to +A, back through 0 to -A and home, A
        # close to the combined reach; lateral, vertical and attitude wobble on top
        A = 0.95 * (P.aux.upper + (1.0 if slide else 1.2))
        T = 60.0 if slide else 90.0
        w = 2 * math.pi / T

        def cmd(t):
            out = _axis_twist(P, A * w * math.cos(w * t))
            out[1] += 0.25 * 0.6 * math.cos(0.6 * t)
            out[2] += 0.15 * 0.4 * math.cos(0.4 * t)
            out[3] += math.radians(8) * 0.5 * math.cos(0.5 * t)
            out[4] += math.radians(8) * 0.3 * math.cos(0.3 * t)
            return out

        return Scenario(name, _given(duration) or T, cmd)
    raise ChoiceError("scenario", name, SCENARIOS + ("file",))


def scenario_from_file(path, duration: float | None = None) -> Scenario:
    """A twist or wrench CSV (its header decides which), held constant from each row's ``t`` to the next.

    Args:
        path: The CSV file: ``t,vx,vy,vz,wx,wy,wz`` or ``t,fx,fy,fz,tx,ty,tz``.
        duration: Its length [s] (default: up to the last row's time).

    Returns:
        The scenario.

    Raises:
        InputFileError: The columns are neither, a value is not finite, or the times do not
            increase (the line named).
    """
    header = set(read_header(path))
    if {"vx", "wx"} <= header:
        cols, kind = TWIST_COLUMNS, "twist"
    elif {"fx", "tx"} <= header:
        cols, kind = WRENCH_COLUMNS, "wrench"
    else:
        raise InputFileError(path, 1, None, "need columns t,vx,vy,vz,wx,wy,wz or t,fx,fy,fz,tx,ty,tz")
    tab, lines = read_table(path, cols, lines=True)
    t = tab["t"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0])
        raise InputFileError(path, int(lines[k + 1]), "t", f"time must increase ({float(t[k])} then {float(t[k + 1])})")
    values = np.column_stack([tab[c] for c in cols[1:]])

    def cmd(time):
        k = int(np.searchsorted(t, time, side="right")) - 1
        return values[k].copy() if k >= 0 else np.zeros(6)

    return Scenario("file", _given(duration) or float(t[-1]), cmd, kind=kind)
