"""What one point of a sweep runs: a docking, an allocation run, or an identification.

Each job checks a sweep's keys and points before anything runs (:meth:`Job.check`), runs one point
as a pure function of its configuration (:meth:`Job.run`, in a Dask worker), and names its main
figure of merit (``figure``: the heat maps and the table of best points use it; lower is better).
Heavy shared inputs -- the platform models, the lab -- are built once per worker process
(:func:`platform`), not shipped with each task. A point whose configuration the library refuses at
run time (an :class:`~rss_pin.errors.RssPinError`, e.g. a docking whose pose is out of reach)
gives a row with its ``error`` and no figures: a result of the sweep, not a failure of it.
"""

from __future__ import annotations

import copy
import functools
import inspect
import math
import re
import warnings

import numpy as np

from ..errors import ConfigError, RssPinError
from ..simulator.config import DEFAULTS as DOCK_DEFAULTS
from ..simulator.config import _choice  # (the docking config's check of a name among choices)
from ..units import DOCK, DOCK_CONFIG


@functools.cache
def platform(name: str):
    """The platform model, loaded once per process.

    Args:
        name: ``"slide"`` or ``"rotary"``.

    Returns:
        The platform.
    """
    from ..platform.model import load_platform

    return load_platform(name)


@functools.cache
def lab(path: str | None):
    """The lab layout, with both platforms' models, loaded once per process.

    Args:
        path: The layout file (``None``: the shipped one).

    Returns:
        The layout.
    """
    from ..simulator.lab import load_lab

    return load_lab(path)


def _number(value, key, path, lo=None, hi=None, integer=False):
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(path, key, value, "must be a finite number")
    if integer and not float(value).is_integer():
        raise ConfigError(path, key, value, "must be a whole number")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(path, key, value, f"must be within [{lo}, {hi}]")
    return int(value) if integer else float(value)


def _over(defaults: dict, c: dict, path) -> dict:
    """``c`` over a copy of ``defaults``; a key the job does not have is named."""
    extra = set(c) - set(defaults)
    if extra:
        k = sorted(extra)[0]
        raise ConfigError(path, k, c[k], f"unknown key; expected one of {', '.join(defaults)}")
    return {**copy.deepcopy(defaults), **c}


ELEMENT = re.compile(r"^(?P<name>[^\[\]]+)\[(?P<index>\d+)\]$")


def with_point(base: dict, point: dict, defaults: dict | None = None) -> dict:
    """A copy of a base configuration with every dotted key of a point set.

    A key's last part may index a vector, ``chaser.velocity[0]``: that element is set in the
    base's vector, or in a copy of ``defaults``' where the base has none.

    Args:
        base: The sweep's base configuration.
        point: ``{"contact.stiffness": 1e6, "chaser.velocity[0]": 0.02, ...}``.
        defaults: The job's defaults, where an indexed vector is taken from when the base lacks it.

    Returns:
        The configuration of the point.

    Raises:
        ConfigError: A dotted key goes through a value that is not a mapping, or indexes what is
            not a vector, or past its end (the key, its length named).
    """
    out = copy.deepcopy(base)
    for key, value in point.items():
        where, known = out, defaults
        *parents, last = key.split(".")
        for p in parents:
            where = where.setdefault(p, {})
            known = known.get(p) if isinstance(known, dict) else None
            if not isinstance(where, dict):
                raise ConfigError("<sweep>", key, value, f"{p} is not a mapping in the base")
        m = ELEMENT.match(last)
        if m is None:
            where[last] = value
            continue
        name, index = m["name"], int(m["index"])
        vector = where.get(name, known.get(name) if isinstance(known, dict) else None)
        if not isinstance(vector, list | tuple):
            raise ConfigError("<sweep>", key, value, f"{name} is not a vector in the base or the defaults")
        if index >= len(vector):
            raise ConfigError("<sweep>", key, value, f"index {index} is past the end of {name}, of length "
                              f"{len(vector)} (0 to {len(vector) - 1})")
        where[name] = [*vector[:index], value, *vector[index + 1:]]
    return out


class Job:
    name = ""
    figure = ""
    figures: tuple = ()
    defaults: dict = {}  # the job's configuration where a point does not set it (vectors an axis indexes)
    units: dict = {}  # the units of its configuration's keys and its figures (the figures' axes)

    @classmethod
    def check(cls, sweep) -> None:
        """Check every point of a sweep by this job's configuration.

        Args:
            sweep: The sweep.

        Raises:
            ConfigError: A point's configuration is wrong (the key and the value named).
        """
        for point in sweep.points():
            cls.config(with_point(sweep.base, point, cls.defaults), sweep.source)

    @classmethod
    def config(cls, c: dict, path) -> dict:  # pragma: no cover - every job has its own
        """The job's configuration: the point's keys over its defaults, checked.

        Args:
            c: The base with the point set.
            path: The sweep file, for errors.

        Returns:
            The checked configuration.

        Raises:
            ConfigError: A key is unknown or its value wrong.
        """
        raise NotImplementedError

    @classmethod
    def run(cls, config: dict, path="<sweep>") -> dict:  # pragma: no cover
        """Run one point.

        Args:
            config: The checked configuration (:meth:`config`'s).
            path: The sweep file (a controller beside it is found; named in errors).

        Returns:
            The job's figures by name.
        """
        raise NotImplementedError


class DockJob(Job):
    """A docking run (:func:`~rss_pin.simulator.loop.dock`); figures: its summary, and
    ``restitution_error`` = restitution - restitution_ideal."""

    name = "dock"
    figure = "abs_restitution_error"
    figures = ("restitution", "restitution_ideal", "restitution_error", "abs_restitution_error", "momentum_before",
               "momentum_after", "energy_before", "energy_after", "contact_duration", "peak_force",
               "saturated_ticks", "dropped_samples", "restitution_normal", "restitution_normal_ideal", "impulse_apart",
               "delay_measured", "contacts", "contact")
    defaults = DOCK_DEFAULTS
    units = {**DOCK_CONFIG, **DOCK, "restitution_error": "1", "abs_restitution_error": "1"}

    @classmethod
    def config(cls, c, path):
        """The docking's checked configuration (:func:`~rss_pin.simulator.config.dock_config`)."""
        from ..simulator.config import dock_config

        return dock_config(c, path)

    @classmethod
    def run(cls, config, path="<sweep>"):
        """Prepare and run the docking and its ideal; see :meth:`Job.run`."""
        from ..simulator.loop import Docking

        d = Docking(config, lab=lab(config["lab"]), source=path)
        log = d.run()
        s = log.summary
        ideal = d.ideal_of(log) or {}
        s["restitution_ideal"] = ideal.get("restitution")
        s["restitution_normal_ideal"] = ideal.get("restitution_normal")
        s["delay_measured"] = d.response.delay
        out = {k: s.get(k) for k in cls.figures}
        e, ideal = s.get("restitution"), s.get("restitution_ideal")
        out["restitution_error"] = None if e is None or ideal is None else e - ideal
        out["abs_restitution_error"] = None if out["restitution_error"] is None else abs(out["restitution_error"])
        return out


COMPARE_DEFAULTS = {"platform": "slide", "scenario": "impulse", "strategy": "workspace", "dt": 4e-3,
                    "duration": None, "impose": False, "margin": 0.005, "speed_margin": 0.98, "params": {}}


class CompareJob(Job):
    """An allocation run (:func:`~rss_pin.allocation.sim.run`): a platform, a scenario, a strategy
    and its parameters (``params.kp``, ``params.alpha_aux``, ...); figures: the run's metrics."""

    name = "compare"
    figure = "settling_time"
    figures = ("reach", "max_abs_e", "settling_time", "drift_position", "min_leg_margin", "time_saturated")
    defaults = COMPARE_DEFAULTS
    units = {"dt": "s", "duration": "s", "margin": "m", "speed_margin": "1", "settling_time": "s",
             "time_saturated": "s", "drift_position": "m", "drift_rotation": "rad", "min_leg_margin": "m"}

    @classmethod
    def config(cls, c, path):
        """The allocation run's checked configuration, its strategy's parameters too; see :meth:`Job.config`."""
        from ..allocation.scenarios import SCENARIOS
        from ..solvers import STRATEGIES

        out = _over(COMPARE_DEFAULTS, c, path)
        _choice(out["platform"], "platform", path, ("slide", "rotary"))
        _choice(out["scenario"], "scenario", path, SCENARIOS)
        _choice(out["strategy"], "strategy", path, tuple(STRATEGIES))
        out["dt"] = _number(out["dt"], "dt", path, 1e-5, 0.1)
        if out["duration"] is not None:
            out["duration"] = _number(out["duration"], "duration", path, 1e-3, 3600.0)
        if not isinstance(out["impose"], bool):
            raise ConfigError(path, "impose", out["impose"], "must be true or false")
        out["margin"] = _number(out["margin"], "margin", path, 0.0, 0.5)
        out["speed_margin"] = _number(out["speed_margin"], "speed_margin", path, 1e-3, 1.0)
        params = out["params"]
        if not isinstance(params, dict):
            raise ConfigError(path, "params", params, "must be a mapping of the strategy's parameters")
        accepted = [p for p in inspect.signature(STRATEGIES[out["strategy"]].__init__).parameters if p != "self"]
        for k, v in params.items():
            if k not in accepted:
                raise ConfigError(path, f"params.{k}", v, f"not a parameter of {out['strategy']} "
                                                          f"(it takes {', '.join(accepted) or 'none'})")
            params[k] = _number(v, f"params.{k}", path)
        return out

    @classmethod
    def run(cls, config, path="<sweep>"):
        """Run the scenario with the strategy; see :meth:`Job.run`."""
        from ..allocation.sim import run
        from ..solvers import make_strategy

        c = config
        log = run(platform(c["platform"]), c["scenario"], make_strategy(c["strategy"], **c["params"]), c["dt"],
                  duration=c["duration"], impose=c["impose"], margin=c["margin"], speed_margin=c["speed_margin"])
        return {k: log.metrics.get(k) for k in cls.figures}


IDENTIFY_DEFAULTS = {"platform": "slide", "program": "dynamic", "duration": 60.0, "rate": 250.0, "pushes": 0,
                     "seed": 0, "method": "joint", "force_noise": 0.3, "torque_noise": 0.03, "position_noise": 2e-6,
                     "rotation_noise": 1e-5}


class IdentifyJob(Job):
    """A synthetic log (:func:`~rss_pin.zerog.synthetic.make_log`) identified by one method;
    figures: the errors against the truth."""

    name = "identify"
    figure = "mass_error"
    figures = ("mass_error", "com_error", "inertia_error", "force_bias_error", "torque_bias_error", "unidentifiable")
    defaults = IDENTIFY_DEFAULTS
    units = {"duration": "s", "rate": "Hz", "mass_error": "1 (of the mass)", "com_error": "m",
             "inertia_error": "1 (of the inertia's norm)", "force_bias_error": "N", "torque_bias_error": "N m"}

    @classmethod
    def config(cls, c, path):
        """The synthetic log's and the fit's checked configuration; see :meth:`Job.config`."""
        from ..zerog.identification import METHODS

        out = _over(IDENTIFY_DEFAULTS, c, path)
        _choice(out["platform"], "platform", path, ("slide", "rotary"))
        _choice(out["program"], "program", path, ("dynamic", "paper"))
        _choice(out["method"], "method", path, METHODS)
        out["duration"] = _number(out["duration"], "duration", path, 5.0, 3600.0)
        out["rate"] = _number(out["rate"], "rate", path, 10.0, 1e4)
        out["pushes"] = _number(out["pushes"], "pushes", path, 0, 1000, integer=True)
        out["seed"] = _number(out["seed"], "seed", path, 0, 2**32 - 1, integer=True)
        for k in ("force_noise", "torque_noise", "position_noise", "rotation_noise"):
            out[k] = _number(out[k], k, path, 0.0, 1e3)
        return out

    @classmethod
    def run(cls, c, path="<sweep>"):
        """Make the synthetic log, identify it, and compare with the truth; see :meth:`Job.run`."""
        from ..zerog.identification import IdentifiabilityWarning, identify_log
        from ..zerog.synthetic import dynamic_program, make_log, paper_program, ur20_payload

        P = platform(c["platform"])
        truth = ur20_payload(P)
        prog = dynamic_program(P, c["duration"]) if c["program"] == "dynamic" else paper_program(P)
        log = make_log(P, truth, prog, c["rate"], pushes=c["pushes"], seed=c["seed"], force_noise=c["force_noise"],
                       torque_noise=c["torque_noise"], position_noise=c["position_noise"],
                       rotation_noise=c["rotation_noise"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            res = identify_log(log, P.sensor_placement, c["method"])
        pl, b = res.payload, log.truth["bias"]
        return {"mass_error": abs(pl.mass - truth.mass) / truth.mass,
                "com_error": float(np.abs(pl.com - truth.com).max()),
                "inertia_error": (float(np.linalg.norm(pl.inertia - truth.inertia) / np.linalg.norm(truth.inertia))
                                  if res.inertia_identified else None),
                "force_bias_error": float(np.abs(res.force_bias - b[:3]).max()),
                "torque_bias_error": float(np.abs(res.torque_bias - b[3:]).max()),
                "unidentifiable": ",".join(res.diagnostics["unidentifiable"])}


JOBS = {cls.name: cls for cls in (DockJob, CompareJob, IdentifyJob)}


def run_point(job: str, base: dict, point: dict, path: str = "<sweep>") -> dict:
    """One task of a sweep: a job's figures at one point.

    Args:
        job: The job's name (:data:`JOBS`).
        base: The sweep's base configuration.
        point: The point's dotted keys and values.
        path: The sweep file, for errors.

    Returns:
        The job's figures, plus ``error`` (``None``, or the message of the
        :class:`~rss_pin.errors.RssPinError` that refused the point) and ``seconds``, the task's
        wall time.
    """
    import time

    cls = JOBS[job]
    t0 = time.perf_counter()
    try:
        out = {**cls.run(cls.config(with_point(base, point, cls.defaults), path), path), "error": None}
    except RssPinError as exc:
        out = {**dict.fromkeys(cls.figures), "error": str(exc)}
    out["seconds"] = time.perf_counter() - t0
    return out
