r"""The user's guidance and control in the docking loop: the controller interface, its checks, and
two built-in controllers that serve as examples and tests.

A controller is any callable ``controller(t, chaser, target)`` called once a tick (after the
sensors are read, before the spacecraft advance). Each argument is a :class:`SpacecraftState`. It
returns ``(wrench_chaser, wrench_target)``, each ``[f; tau]`` in {L} at the centre of mass [N, N m]:
the thrusters' and the attitude control's, held over the tick beside the contact. Each is bounded
by its spacecraft's ``max_force`` and ``max_torque`` (the force's and the torque's norms, scaled
down along their own direction). A controller that raises, or returns anything but two sets of six
finite numbers, stops the run with the reason (:class:`ControllerError`).

A controller with a ``reset(period)`` method is reset at the start of each run, told its period
[s] (an FMU's clock starts again there).

In a docking YAML, ``controller: package.module:name`` names one (``approach`` and ``station``
are this module's); with ``controller_args`` the name is a factory, called once with them as
keywords, that returns the controller.
"""

from __future__ import annotations

import importlib
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _kernels as _k
from ..errors import ConfigError, RssPinError
from ..spatial import exp_so3
from ..zerog.estimation import quat_to_matrix_batch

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
    d, dd = geo.state_and_units(chaser, target)[:2]
    Rt = target.R
    RtT = Rt.T
    q = np.empty(4)
    _k.quaternion_wxyz(np.ascontiguousarray(RtT @ chaser.R), q)
    tip = chaser.c + chaser.R @ geo.tip - target.c
    return Ports(RtT @ tip - geo.face, q, -float(d), float(dd), Rt @ geo.normal)


class _PortsOnce(Ports):
    """:class:`Ports` computed when first read, during the controller's call: a controller that
    never reads them pays nothing for them. The bodies change in place after the call, so ports
    first read after it are refused (read them in the call, or keep what was read)."""

    def __init__(self, geo, chaser, target):  # (no field set yet: the first read fills them all)
        object.__setattr__(self, "_bodies", (geo, chaser, target))

    def __getattr__(self, name):
        if name.startswith("__") or name == "_bodies":
            raise AttributeError(name)
        source = self.__dict__.get("_bodies")
        if source is None:
            raise RuntimeError(f"the ports' {name} read after the controller's call that was given them "
                               "(read them in the call, or keep the values read)")
        ports = ports_of(*source)
        for field_name in ("position", "quaternion", "range", "closing_rate", "normal"):
            object.__setattr__(self, field_name, getattr(ports, field_name))
        return getattr(ports, name)

    def close(self) -> None:
        """End the call: ports not read by now can no longer be (the bodies move on)."""
        if "range" not in self.__dict__:
            object.__setattr__(self, "_bodies", None)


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
    values = w.tolist()  # (six numbers: plain floats beat NumPy's calls)
    if not all(map(math.isfinite, values)):
        raise ControllerError(t, f"the {side}'s wrench {values} is not finite")
    nf, nt = math.hypot(*values[:3]), math.hypot(*values[3:])
    if nf > max_force:
        w[:3] *= max_force / nf
    if nt > max_torque:
        w[3:] *= max_torque / nt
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
            Rt = quat_to_matrix_batch(np.asarray(target.quaternion, float)[None])[0]
            lateral = Rt @ p.position
            lateral = lateral - (lateral @ n) * n
            e = -n * (p.range - standoff) - lateral
        return np.concatenate([chaser.mass * (wn * wn * e + 2.0 * damping_ratio * wn * de), np.zeros(3)]), np.zeros(6)

    return control


#: ``navigation:`` in a docking YAML: what the controller is told of the states (all zero: the truth)
NAVIGATION = {"position_noise": 0.0, "velocity_noise": 0.0, "attitude_noise": 0.0, "rate_noise": 0.0,
              "position_bias": [0.0, 0.0, 0.0], "velocity_bias": [0.0, 0.0, 0.0], "latency": 0.0, "rate": None,
              "seed": 0}
#: ``thrusters:`` in a docking YAML: what the spacecraft receive of the controller's wrench
THRUSTERS = {"max_force": None, "max_torque": None, "min_impulse": 0.0, "pwm_period": None}


def _finite(value, key, path, nonneg=True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
            or (nonneg and value < 0):
        raise ConfigError(path, key, value, "must be a finite number" + (" >= 0" if nonneg else ""))
    return float(value)


def whole_ticks(value, key, path, dt: float, what: str) -> int:
    """A rate [Hz] or a period [s] (``what``: ``rate`` or ``period``) as a whole number of ticks.

    Args:
        value: The rate or the period.
        key: Its key in the YAML (for the error).
        path: The configuration's file (for the error).
        dt: The loop's period [s].
        what: ``rate`` or ``period``.

    Returns:
        The ticks in a period, at least one.

    Raises:
        ConfigError: It is not a whole number of ticks (the ticks it makes named).
    """
    period = 1.0 / value if what == "rate" else value
    n = period / dt
    if not n >= 1.0 - 1e-9 or abs(n - round(n)) > 1e-6 * n:
        raise ConfigError(path, key, value, f"must make a whole number of the loop's {dt * 1e3:g} ms ticks "
                                            f"(got {n:.4g} ticks)")
    return int(round(n))


def _block(value, name: str, defaults: dict, path) -> dict | None:
    """An optional block of the YAML (``None``: absent) over its defaults, its keys checked."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ConfigError(path, name, value, f"must be null or a mapping of {', '.join(defaults)}")
    for key in value:
        if key not in defaults:
            raise ConfigError(path, f"{name}.{key}", value[key], f"unknown key; expected one of {', '.join(defaults)}")
    return {**defaults, **value}


def navigation_config(value, path, rate: float) -> dict | None:
    """The checked ``navigation`` block (:data:`NAVIGATION`'s keys; ``None``: the truth).

    Args:
        value: The YAML's value.
        path: The configuration's file (for the error).
        rate: The loop rate [Hz].

    Returns:
        Every key, filled from the defaults, or ``None``.

    Raises:
        ConfigError: A key is unknown, a noise, the latency or a bias is not finite (or negative),
            or the rate or the latency is not a whole number of ticks.
    """
    c = _block(value, "navigation", NAVIGATION, path)
    if c is None:
        return None
    for key in ("position_noise", "velocity_noise", "attitude_noise", "rate_noise", "latency"):
        c[key] = _finite(c[key], f"navigation.{key}", path)
    for key in ("position_bias", "velocity_bias"):
        v = c[key]
        if not isinstance(v, list | tuple) or len(v) != 3:
            raise ConfigError(path, f"navigation.{key}", v, "must be three numbers")
        c[key] = [_finite(x, f"navigation.{key}[{i}]", path, nonneg=False) for i, x in enumerate(v)]
    dt = 1.0 / rate
    if c["latency"] > 0:
        whole_ticks(c["latency"], "navigation.latency", path, dt, "period")
    if c["rate"] is not None:
        whole_ticks(_finite(c["rate"], "navigation.rate", path), "navigation.rate", path, dt, "rate")
    if isinstance(c["seed"], bool) or not isinstance(c["seed"], int) or c["seed"] < 0:
        raise ConfigError(path, "navigation.seed", c["seed"], "must be a whole number >= 0")
    return c


def thrusters_config(value, path, rate: float) -> dict | None:
    """The checked ``thrusters`` block (:data:`THRUSTERS`'s keys; ``None``: the wrench as commanded).

    Args:
        value: The YAML's value.
        path: The configuration's file (for the error).
        rate: The loop rate [Hz].

    Returns:
        Every key, filled from the defaults, or ``None``.

    Raises:
        ConfigError: A key is unknown, a limit is not three positive numbers, the minimum impulse is
            negative, or the pulse-width period is not a whole number of ticks or has no
            ``max_force`` to fire at.
    """
    c = _block(value, "thrusters", THRUSTERS, path)
    if c is None:
        return None
    for key in ("max_force", "max_torque"):
        v = c[key]
        if v is None:
            continue
        if not isinstance(v, list | tuple) or len(v) != 3:
            raise ConfigError(path, f"thrusters.{key}", v, "must be three positive numbers (body x, y, z)")
        c[key] = [_finite(x, f"thrusters.{key}[{i}]", path) for i, x in enumerate(v)]
        if min(c[key]) <= 0:
            raise ConfigError(path, f"thrusters.{key}", v, "must be three positive numbers (body x, y, z)")
    c["min_impulse"] = _finite(c["min_impulse"], "thrusters.min_impulse", path)
    if c["pwm_period"] is not None:
        whole_ticks(_finite(c["pwm_period"], "thrusters.pwm_period", path), "thrusters.pwm_period", path, 1.0 / rate,
               "period")
        if c["max_force"] is None:
            raise ConfigError(path, "thrusters.pwm_period", c["pwm_period"],
                              "on/off thrusters fire at max_force: give thrusters.max_force")
    return c


class Navigation:
    """What the controller is told of both spacecraft: the true states, ``latency`` old, sampled at
    its own ``rate`` (held between), with white noise and a constant bias.

    Args:
        dt: The loop's period [s].
        **config: :data:`NAVIGATION`'s keys (checked: :func:`navigation_config`).
    """

    def __init__(self, dt: float, **config):
        c = {**NAVIGATION, **config}
        self.lag = int(round(c["latency"] / dt))
        self.every = 1 if c["rate"] is None else int(round(1.0 / (c["rate"] * dt)))
        self.sigma = np.repeat([c["position_noise"], c["velocity_noise"], c["attitude_noise"], c["rate_noise"]], 3)
        self.sigma_both = np.tile(self.sigma, 2)
        self.noisy = bool(self.sigma.any())
        self.attitude = c["attitude_noise"] > 0
        self.bias = np.concatenate([c["position_bias"], c["velocity_bias"], np.zeros(6)])
        self.rng = np.random.default_rng(c["seed"])
        self.history: dict = {}  # each side's last lag + 1 states [c, v, R (9), w], a ring
        self.out = None
        self.k = 0

    def observe(self, bodies: dict) -> dict:
        """This tick's estimate of each body (call once a tick).

        Args:
            bodies: Each side's true :class:`~rss_pin.simulator.bodies.Body`.

        Returns:
            Each side's estimate, a :class:`~rss_pin.simulator.bodies.Body` (the same objects,
            updated at the navigation's rate).
        """
        from .bodies import Body

        k, n = self.k, self.lag + 1
        self.k += 1
        if self.out is None:
            self.out = {s: Body(b.mass, b.inertia, b.c, b.v, b.R) for s, b in bodies.items()}
            self.history = {s: np.empty((n, 18)) for s in bodies}
            self._att = np.empty(14)
        (sa, a), (sb, b) = bodies.items()
        # the truth of this tick, into the ring: [c, v, R, w], both angular velocities in one call
        att = self._att
        _k.log_attitudes(att, 0, a.R, a.L, a.inertia_inv, b.R, b.L, b.inertia_inv)
        np.concatenate((a.c, a.v, a.R.ravel(), att[4:7]), out=self.history[sa][k % n])
        np.concatenate((b.c, b.v, b.R.ravel(), att[11:14]), out=self.history[sb][k % n])
        if k % self.every:
            return self.out
        old = max(0, k - self.lag) % n  # (the oldest kept: lag ticks ago, or the first)
        # (both sides' draws at once: the same numbers, in the same order, as one side's after the other)
        noise = self.sigma_both * self.rng.standard_normal(24) if self.noisy else None
        for i, (s, est) in enumerate(self.out.items()):
            x = self.history[s][old]
            e = self.bias if noise is None else self.bias + noise[12 * i:12 * i + 12]
            R = x[6:15].reshape(3, 3)
            # (a copy: the ring's row is the truth of a later tick before the next sample is taken)
            est.R = np.ascontiguousarray(exp_so3(e[6:9]) @ R) if self.attitude else R.copy()
            est.c = x[:3] + e[:3]
            est.v = x[3:6] + e[3:6]
            est.L = est.R @ (est.inertia @ (est.R.T @ (x[15:] + e[9:])))
        return self.out


class Thrusters:
    """What a spacecraft receives of its controller's wrench: each body axis saturated, commands
    below the minimum impulse bit dropped, and on/off thrusters fired by pulse-width modulation.

    Args:
        dt: The loop's period [s].
        hold: The controller's period [ticks] (a proportional command's impulse is over it).
        **config: :data:`THRUSTERS`'s keys (checked: :func:`thrusters_config`).
    """

    def __init__(self, dt: float, hold: int = 1, **config):
        c = {**THRUSTERS, **config}
        inf = (math.inf,) * 3
        self.limit = np.array([*(c["max_force"] or inf), *(c["max_torque"] or inf)], float)
        self.min_impulse = c["min_impulse"]
        self.dt, self.hold = dt, hold
        self.lower = -self.limit
        self.period = None if c["pwm_period"] is None else int(round(c["pwm_period"] / dt))
        self.level = np.where(np.isfinite(self.limit), self.limit, 0.0)  # (an on/off axis' force)
        self.proportional = ~np.isfinite(self.limit)  # (axes without a limit: as commanded)
        self.on = np.zeros(6)  # the ticks each axis fires in this period (PWM)
        self.pulse = np.zeros(6)

    def apply(self, wrench, R, k: int) -> np.ndarray:
        """The wrench received at tick ``k`` for a commanded one.

        Args:
            wrench: ``[f; tau]`` in {L} (6,), as the controller commands it.
            R: The spacecraft's attitude (the thrusters are fixed in its body).
            k: The tick's index in the run.

        Returns:
            ``[f; tau]`` in {L} (6,).
        """
        u = (np.asarray(wrench, float).reshape(2, 3) @ R).reshape(6)  # (body axes: R^T f, R^T tau)
        np.clip(u, self.lower, self.limit, out=u)
        if self.period is None:
            if self.min_impulse > 0.0:  # a proportional command whose impulse over its period is below the bit
                u[:3][np.abs(u[:3]) * (self.dt * self.hold) < self.min_impulse] = 0.0
        else:
            phase = k % self.period
            if phase == 0:  # each period: as many ticks on at the full force as the mean asks
                on = np.rint(np.abs(u) / self.limit * self.period)  # (0 where there is no limit)
                on[:3][on[:3] * self.dt * self.limit[:3] < self.min_impulse] = 0.0
                self.on, self.pulse = on, np.sign(u) * self.level
            pulsed = np.where(phase < self.on, self.pulse, 0.0)
            u = np.where(self.proportional, u, pulsed)
        return (u.reshape(2, 3) @ R.T).reshape(6)


class ControlChain:
    """The user's controller in the loop, a tick at a time: navigation (what it is told), the
    controller at its own rate (its wrench held between calls), the bounds, then the thrusters
    (what the spacecraft receive).

    Args:
        controller: The callable ``(t, chaser, target) -> (wrench_chaser, wrench_target)``.
        name: How errors name it (:func:`controller_name`).
        config: The docking's checked configuration (``controller_rate``, ``navigation``,
            ``thrusters``, each side's ``max_force`` and ``max_torque``).
        dt: The loop's period [s].
    """

    def __init__(self, controller, name: str, config: dict, dt: float):
        self.controller, self.name, self.dt = controller, name, dt
        rate = config.get("controller_rate")
        self.every = 1 if rate is None else int(round(1.0 / (rate * dt)))
        self.period = self.every * dt
        nav, thr = config.get("navigation"), config.get("thrusters")
        self.navigation = Navigation(dt, **nav) if nav else None
        self.thrusters = {s: Thrusters(dt, self.every, **thr) for s in _SIDES} if thr else None
        self.bounds = {s: (config[s]["max_force"], config[s]["max_torque"]) for s in _SIDES}
        self.k = 0
        self.held = None
        if callable(getattr(controller, "reset", None)):  # (a controller with state of its own: a run's start)
            controller.reset(self.period)

    def __call__(self, t: float, bodies: dict, W: dict, geo, tick: int | None = None) -> dict:
        """Each spacecraft's wrench from the controller this tick.

        Args:
            t: The tick's time [s].
            bodies: Each side's true :class:`~rss_pin.simulator.bodies.Body`.
            W: Each side's sensed wrench at its centre of mass, {L} (6,).
            geo: The contact geometry (:class:`~rss_pin.simulator.contact.PairGeometry`), for the ports.
            tick: The tick's index in the run (default: the calls counted).

        Returns:
            ``{side: [f; tau]}`` in {L} at each centre of mass, as the spacecraft receive it.

        Raises:
            ControllerError: The controller raised, returned what no thruster can do, or took more
                CPU time than its period.
        """
        k = self.k if tick is None else tick
        self.k = k + 1
        seen = self.navigation.observe(bodies) if self.navigation is not None else bodies
        if self.held is None or k % self.every == 0:
            a, b = seen["chaser"], seen["target"]
            # both attitudes and angular velocities in one compiled call: [q_a, w_a, q_b, w_b]
            att = np.empty(14)
            _k.log_attitudes(att, 0, a.R, a.L, a.inertia_inv, b.R, b.L, b.inertia_inv)
            ports = _PortsOnce(geo, a, b)
            chaser = SpacecraftState(a.c.copy(), att[0:4], np.concatenate((a.v, att[4:7])), W["chaser"].copy(),
                                     a.mass, ports)
            target = SpacecraftState(b.c.copy(), att[7:11], np.concatenate((b.v, att[11:14])), W["target"].copy(),
                                     b.mass, ports)
            c0 = time.thread_time()
            try:
                out = self.controller(t, chaser, target)
            except Exception as exc:  # (the user's code: whatever it raises stops the run, with its reason)
                raise ControllerError(t, f"raised {type(exc).__name__}: {exc}", k, self.name) from exc
            finally:
                ports.close()
            # its own CPU time, so that a stall of a busy machine is not counted against it
            took = time.thread_time() - c0
            if took > self.period:
                raise ControllerError(t, f"took {took * 1e3:.3g} ms of CPU, beyond its period of "
                                         f"{self.period * 1e3:g} ms", k, self.name)
            if not isinstance(out, tuple | list) or len(out) != 2:
                raise ControllerError(t, f"returned {out!r}, not (wrench_chaser, wrench_target)", k, self.name)
            held = {}
            for s, w in zip(_SIDES, out, strict=True):
                try:
                    held[s] = bounded(w, *self.bounds[s], s, t)
                except ControllerError as exc:
                    raise ControllerError(t, exc.reason, k, self.name) from None
            self.held = held
        if self.thrusters is None:
            return self.held
        return {s: self.thrusters[s].apply(self.held[s], bodies[s].R, k) for s in _SIDES}


_SIDES = ("chaser", "target")


BUILT_IN = {"approach": approach, "station": station}


def _config_folder(path) -> str | None:
    """The folder of a configuration file (``None``: not a file, such as ``<config>``)."""
    if not isinstance(path, str | Path) or str(path).startswith("<"):
        return None
    p = Path(path)
    return str(p.resolve().parent) if p.is_file() else None


def load_controller(spec: str, args: dict | None = None, path="<config>", period: float = 0.004):
    """The controller a docking configuration names.

    ``package.module:name`` is imported from the configuration file's folder first (put at the
    front of ``sys.path``, as a script's folder is), then from the Python path; ``fmu:PATH`` is an
    FMI 2.0 co-simulation unit (:class:`~rss_pin.simulator.fmu.FmuController`), ``PATH`` from the
    configuration's folder, ``args`` its parameters.

    Args:
        spec: ``package.module:name``, or the name of a built-in (``approach``, ``station``).
        args: Keywords for the named factory (``None``: the name is the controller itself, or a
            built-in factory called with its defaults).
        path: The configuration's file (its folder is searched first; named in the errors).
        period: The controller's period [s] (an FMU is stepped over it).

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
    if module == "fmu" and sep:  # an FMI 2.0 co-simulation unit, from the configuration's folder
        from .fmu import FmuController

        folder = _config_folder(path)
        unit = Path(name) if folder is None or Path(name).is_absolute() else Path(folder) / name
        return FmuController(unit, args, period, path)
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


__all__ = ["NAVIGATION", "THRUSTERS", "ControlChain", "ControllerError", "Navigation", "Ports", "SpacecraftState",
           "Thrusters", "approach", "bounded", "controller_name", "load_controller", "navigation_config", "ports_of",
           "station", "thrusters_config", "whole_ticks"]
