"""The docking run's configuration: defaults, and a check of every key before anything runs.

:func:`dock_config` merges a user's mapping (or YAML file) into :data:`DEFAULTS` and raises
:class:`~rss_pin.errors.ConfigError` naming the key and the value for an unknown key, a wrong type,
a value out of its range. Units are SI; velocities are twists ``[v; w]`` of the spacecraft's centre
of mass in {L}; inertias are principal moments about it [kg m^2].
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

from ..errors import ConfigError
from ..io import read_yaml
from ..solvers import STRATEGIES
from .contact import EXPONENT_RANGE, LAWS
from .filters import filter_spec
from .gnc import navigation_config, thrusters_config, whole_ticks
from .orbit import APPROACHES

METHODS = ("model", "damping", "passivity", "none")  # the first is the default

DEFAULTS = {
    "rate": 250.0,          # Hz, loop rate (sensor sample -> command)
    "duration": 6.0,        # s
    "delay": 0.004,         # s, emulated lab: from the state a sensor sample shows to the motion that answers it
    "compensation": METHODS[0],
    "noise": False,         # bias, noise, quantisation of the sensors and encoders
    "payload": "known",     # known: true mass properties, sensors tared; identified: from an excitation run
    "orbit": None,          # or {mean_motion: n, approach: vbar | rbar}: Clohessy-Wiltshire (see simulator.orbit)
    "strategy": "workspace",  # allocation strategy of both platforms (rss_pin.solvers)
    # the emulated lab's servos: one value for every axis, seven ([aux, l1..l6]), or {chaser: .., target: ..}
    "servo_lag": 0.0,       # s, first-order lag
    "servo_bandwidth": None,  # Hz, or null: natural frequency of the second-order response in series with it
    "servo_damping_ratio": 0.7,  # of that response
    "jitter": 0.0,          # s: each command datagram's transport delay varies by up to this either way
    "sensor_filter": None,  # the sensors' filter: null, mean, a cut-off [Hz], or {kind: lowpass, cutoff, order}
    "sensor_rate": 4000.0,  # Hz: the rate a filtered sensor samples at
    "delay_known": None,    # s, or null: the loop measures the lab's delay and servo before the run
    "accept_response": False,  # run on a measured response that is no model of the lab (it says why)
    "seed": 0,              # of the emulated lab's noise
    "controller": None,     # or package.module:name (or approach, station): the user's GNC, called each tick
    "controller_args": None,  # or a mapping: the controller's name is then a factory, called with these
    "controller_rate": None,  # Hz, or null: every tick; its wrench is held between its calls
    "navigation": None,     # or {position_noise, velocity_noise, attitude_noise, rate_noise, position_bias,
                            #     velocity_bias, latency, rate, seed}: what the controller is told (gnc.NAVIGATION)
    "thrusters": None,      # or {max_force, max_torque, min_impulse, pwm_period}: what it gets (gnc.THRUSTERS)
    "lab": None,            # a lab layout YAML (default: the shipped urdf/lab.yaml)
    # wrench: a constant thrust [f; tau] in {L} at the centre of mass [N, N m] (sustained contact)
    # max_force, max_torque: the controller's wrench is bounded by these norms [N, N m]
    "chaser": {"mass": 500.0, "inertia": [120.0, 150.0, 100.0], "velocity": [0.05, 0, 0, 0, 0, 0],
               "wrench": [0, 0, 0, 0, 0, 0], "max_force": 100.0, "max_torque": 50.0},
    "target": {"mass": 800.0, "inertia": [200.0, 220.0, 180.0], "velocity": [0, 0, 0, 0, 0, 0],
               "wrench": [0, 0, 0, 0, 0, 0], "max_force": 100.0, "max_torque": 50.0},
    # law: linear k d + c d' | hunt-crossley d^1.5 (k + c d') | power d^exponent (k + c d') |
    # stiffening k d (1 + (d/depth)^2) + c d' | flores k d^1.5 (1 + 8 (1 - e) / (5 e) d'/v0), e: restitution
    "contact": {"stiffness": 1.0e5, "damping": 600.0, "gap": 0.10, "offset": [0.0, 0.0],
                "law": "linear", "exponent": 1.5, "friction": 0.0, "depth": 1.0e-3, "restitution": 0.8},
}


def _number(value, key, path, *, positive=False, nonneg=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(path, key, value, "must be a number")
    if integer and not float(value).is_integer():
        raise ConfigError(path, key, value, "must be an integer")
    if not math.isfinite(value):
        raise ConfigError(path, key, value, "must be finite")
    if positive and not value > 0:
        raise ConfigError(path, key, value, "must be positive")
    if nonneg and value < 0:
        raise ConfigError(path, key, value, "must not be negative")
    return int(value) if integer else float(value)


# beyond these a run means nothing (a platform far slower than its spacecraft stops it inelastically,
# which the loop models; these bounds only keep the numbers meaningful)
LIMITS = {
    "servo_lag": (1.0, "s"),
    "servo_bandwidth": (1e4, "Hz"),
    "servo_damping_ratio": (10.0, ""),
    "wrench": (1e5, "N or N m"),
    "velocity": (50.0, "m/s or rad/s (50 times the aux axes' speed)"),
    "contact.stiffness": (1e10, "N/m"),
    "contact.damping": (1e8, "N s/m"),
    "contact.friction": (5.0, ""),
}


def _at_most(value, key, path, limit_key=None):
    limit, unit = LIMITS[limit_key or key]
    if abs(value) > limit:
        bound = f"within +-{limit:g}" if limit_key else f"at most {limit:g}"
        raise ConfigError(path, key, value, f"must be {bound} {unit}".rstrip())
    return value


def _choice(value, key, path, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ConfigError(path, key, value, f"must be one of {', '.join(choices)}")
    return value


def _vector(value, key, path, n, what: str = "", **checks):
    """A list of ``n`` numbers, each :func:`_number` with ``checks``."""
    if not isinstance(value, list | tuple) or len(value) != n:
        raise ConfigError(path, key, value, f"must be a list of {n} numbers{what}")
    return [_number(x, f"{key}[{i}]", path, **checks) for i, x in enumerate(value)]


def _merge(base: dict, user, path, where=""):
    if not isinstance(user, dict):
        raise ConfigError(path, where or "(top)", user, "must be a mapping")
    for key, value in user.items():
        full = f"{where}.{key}" if where else str(key)
        if key not in base:
            raise ConfigError(path, full, value, f"unknown key; expected one of {', '.join(base)}")
        if isinstance(base[key], dict):
            _merge(base[key], value, path, full)
        else:
            base[key] = value


def dock_config(user=None, path="<config>") -> dict:
    """The checked docking configuration: the user's keys over the defaults.

    Args:
        user: A mapping, a YAML path, or ``None`` (the defaults).
        path: The file the mapping came from, for errors.

    Returns:
        The full configuration, every key checked.

    Raises:
        ConfigError: A key is unknown or its value wrong (the file, the key, the value and the
            limit named), or the YAML file cannot be read or parsed.
    """
    if isinstance(user, str | Path):
        path = Path(user)
        user = read_yaml(path) or {}
    c = copy.deepcopy(DEFAULTS)
    if user is not None:
        _merge(c, user, path)
    c["rate"] = _number(c["rate"], "rate", path, positive=True)
    if not 10.0 <= c["rate"] <= 10000.0:
        raise ConfigError(path, "rate", c["rate"], "must be within 10..10000 Hz")
    c["duration"] = _number(c["duration"], "duration", path, positive=True)
    if c["duration"] * c["rate"] > 5e6:
        raise ConfigError(path, "duration", c["duration"], "more than 5e6 ticks at this rate")
    c["delay"] = _number(c["delay"], "delay", path, nonneg=True)
    if c["delay"] > 0.5:
        raise ConfigError(path, "delay", c["delay"], "must be at most 0.5 s")
    c["servo_lag"] = _servo(c["servo_lag"], "servo_lag", path, nonneg=True)
    c["servo_bandwidth"] = _servo(c["servo_bandwidth"], "servo_bandwidth", path, positive=True, none=True)
    c["servo_damping_ratio"] = _servo(c["servo_damping_ratio"], "servo_damping_ratio", path, positive=True)
    c["jitter"] = _number(c["jitter"], "jitter", path, nonneg=True)
    if not c["jitter"] < 0.5 / c["rate"]:
        raise ConfigError(path, "jitter", c["jitter"], f"must be less than half the loop's period, "
                                                         f"{0.5 / c['rate']:g} s (the commands' order is kept)")
    c["sensor_rate"] = _number(c["sensor_rate"], "sensor_rate", path, positive=True)
    if not c["rate"] <= c["sensor_rate"] <= 100000.0:
        raise ConfigError(path, "sensor_rate", c["sensor_rate"], f"must be within {c['rate']:g}..100000 Hz "
                                                                   "(at least the loop rate)")
    c["sensor_filter"] = filter_spec(c["sensor_filter"], "sensor_filter", path, c["rate"])
    if c["delay_known"] is not None:
        c["delay_known"] = _number(c["delay_known"], "delay_known", path, nonneg=True)
        if c["delay_known"] > 0.5:
            raise ConfigError(path, "delay_known", c["delay_known"], "must be at most 0.5 s")
    c["seed"] = _number(c["seed"], "seed", path, nonneg=True, integer=True)
    if not isinstance(c["accept_response"], bool):
        raise ConfigError(path, "accept_response", c["accept_response"], "must be true or false")
    _choice(c["compensation"], "compensation", path, METHODS)
    if not isinstance(c["noise"], bool):
        raise ConfigError(path, "noise", c["noise"], "must be true or false")
    _choice(c["payload"], "payload", path, ("known", "identified"))
    _choice(c["strategy"], "strategy", path, tuple(STRATEGIES))
    if c["lab"] is not None and not isinstance(c["lab"], str):
        raise ConfigError(path, "lab", c["lab"], "must be the path of a lab layout YAML")
    if c["controller"] is not None and not isinstance(c["controller"], str):
        raise ConfigError(path, "controller", c["controller"], "must be package.module:name, approach or station")
    if c["controller_args"] is not None and not isinstance(c["controller_args"], dict):
        raise ConfigError(path, "controller_args", c["controller_args"], "must be a mapping of keywords")
    if c["controller_args"] is not None and c["controller"] is None:
        raise ConfigError(path, "controller_args", c["controller_args"], "needs a controller to pass them to")
    c["navigation"] = navigation_config(c["navigation"], path, c["rate"])
    c["thrusters"] = thrusters_config(c["thrusters"], path, c["rate"])
    if c["controller_rate"] is not None:
        c["controller_rate"] = _number(c["controller_rate"], "controller_rate", path, positive=True)
        whole_ticks(c["controller_rate"], "controller_rate", path, 1.0 / c["rate"], "rate")
    orbit = c["orbit"]
    if orbit is not None:
        if not isinstance(orbit, dict) or "mean_motion" not in orbit or not set(orbit) <= {"mean_motion", "approach"}:
            raise ConfigError(path, "orbit", orbit, "must be null or {mean_motion: n, approach: vbar | rbar}")
        orbit.setdefault("approach", "vbar")
        _choice(orbit["approach"], "orbit.approach", path, tuple(APPROACHES))
        n = orbit["mean_motion"] = _number(orbit["mean_motion"], "orbit.mean_motion", path, positive=True)
        # time-scaled orbits are a normal ground-test choice; one shorter than 8 ticks cannot be sampled
        n_max = 2 * math.pi * c["rate"] / 8
        if n > n_max:
            raise ConfigError(path, "orbit.mean_motion", n, f"an orbit of {2 * math.pi / n:.3g} s is shorter than "
                                                            f"8 ticks at {c['rate']:g} Hz (at most {n_max:.4g} rad/s)")
    for side in ("chaser", "target"):
        s = c[side]
        s["mass"] = _number(s["mass"], f"{side}.mass", path, positive=True)
        s["inertia"] = _vector(s["inertia"], f"{side}.inertia", path, 3)
        a, b, cc = sorted(s["inertia"])
        if a <= 0 or a + b < cc:
            raise ConfigError(path, f"{side}.inertia", s["inertia"],
                              "principal moments must be positive and obey the triangle inequality")
        s["velocity"] = _vector(s["velocity"], f"{side}.velocity", path, 6)
        for i, v in enumerate(s["velocity"]):
            _at_most(v, f"{side}.velocity[{i}]", path, "velocity")
        s["max_force"] = _number(s["max_force"], f"{side}.max_force", path, nonneg=True)
        s["max_torque"] = _number(s["max_torque"], f"{side}.max_torque", path, nonneg=True)
        s["wrench"] = _vector(s["wrench"], f"{side}.wrench", path, 6, " [f; tau] in N and N m")
        for i, w in enumerate(s["wrench"]):
            _at_most(w, f"{side}.wrench[{i}]", path, "wrench")
    k = c["contact"]
    k["stiffness"] = _at_most(_number(k["stiffness"], "contact.stiffness", path, positive=True), "contact.stiffness",
                              path)
    k["damping"] = _at_most(_number(k["damping"], "contact.damping", path, nonneg=True), "contact.damping", path)
    k["gap"] = _number(k["gap"], "contact.gap", path)
    if k["gap"] <= 0:
        raise ConfigError(path, "contact.gap", k["gap"], "the gap is already closed: must be positive")
    k["offset"] = _vector(k["offset"], "contact.offset", path, 2)
    _choice(k["law"], "contact.law", path, LAWS)
    k["exponent"] = _number(k["exponent"], "contact.exponent", path)
    lo, hi = EXPONENT_RANGE
    if not lo <= k["exponent"] <= hi:
        raise ConfigError(path, "contact.exponent", k["exponent"], f"must be within [{lo:g}, {hi:g}]")
    k["friction"] = _at_most(_number(k["friction"], "contact.friction", path, nonneg=True), "contact.friction", path)
    k["depth"] = _number(k["depth"], "contact.depth", path, positive=True)
    k["restitution"] = _number(k["restitution"], "contact.restitution", path, positive=True)
    if not k["restitution"] <= 1.0:
        raise ConfigError(path, "contact.restitution", k["restitution"], "must be within (0, 1]")
    return c


def _servo(value, key, path, none=False, **checks):
    """A servo key's value: one number (or null, where ``none``) for every axis, seven for ``[aux,
    l1..l6]``, or a mapping of either by side; each checked and within :data:`LIMITS`."""
    def one(v, where):
        if v is None and none:
            return None
        v = _number(v, where, path, **checks)
        limit, unit = LIMITS[key]
        if v > limit:
            raise ConfigError(path, where, v, f"must be at most {limit:g} {unit}".rstrip())
        return v

    def axes(v, where):
        if isinstance(v, list | tuple):
            if len(v) != 7:
                raise ConfigError(path, where, v, "must be one number, or seven: the aux's, then each leg's")
            return [one(x, f"{where}[{i}]") for i, x in enumerate(v)]
        return one(v, where)

    if isinstance(value, dict):
        if set(value) != {"chaser", "target"}:
            raise ConfigError(path, key, value, "a mapping must name chaser and target, each one number or seven")
        return {s: axes(value[s], f"{key}.{s}") for s in ("chaser", "target")}
    return axes(value, key)
