"""The lab configuration of ``rss-pin lab run`` and ``rss-pin lab emulate``: where the sensors,
drives and operator streams are, their scales and limits, the watchdogs' thresholds, the docking
run's physics and the emulated lab's faults.

:func:`lab_config` merges a user's mapping (or YAML file) into :func:`defaults` and checks every
key; a bad one raises :class:`~rss_pin.errors.ConfigError` naming it. ``rss-pin lab config`` prints
:func:`defaults` as YAML for a user to edit. Positions and limits of the drives are per axis, aux
first then legs 1..6, in m (legs, the slide's aux) or rad (the rotary's aux).
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..io import read_yaml
from ..simulator.config import DEFAULTS as DOCK_DEFAULTS
from ..simulator.config import _choice, _merge, _number, _vector, dock_config
from ..simulator.lab import SIDES, Lab, load_lab
from .protocol import INT32, RDT_PORT

PLATFORMS = ("slide", "rotary")
FAULT_KINDS = ("sensor_silent", "sensor_status", "sensor_garbage", "drive_silent", "drive_garbage",
               "operator_nan")
# the docking run's keys that the lab configuration sets itself
_DOCK_OWN = ("rate", "duration", "lab")

# limits of the drives beyond the URDF's speeds: accelerations and jerks [m/s^2, m/s^3 or rad/...],
# the following error at which a drive counts as lost [m or rad]
ACCELERATION = {"slide": [1.0] + [4.0] * 6, "rotary": [1.0] + [4.0] * 6}
JERK = {"slide": [10.0] + [40.0] * 6, "rotary": [10.0] + [40.0] * 6}
FOLLOWING_ERROR = [0.005] * 7


def defaults(layout=None) -> dict:
    """The complete configuration of the emulated lab on 127.0.0.1, every key at its default.

    Args:
        layout: The lab layout YAML the encoder scales come from (default: the shipped one); the
            drives' speeds come from the URDF.

    Returns:
        The configuration.
    """
    lab = load_lab(layout)
    dock = {k: copy.deepcopy(v) for k, v in DOCK_DEFAULTS.items() if k not in _DOCK_OWN}
    sensors, drives = {}, {}
    for k, name in enumerate(PLATFORMS):
        side = lab.chaser if lab.chaser.platform.name == name else lab.target
        P = side.platform
        sensors[name] = {"host": "127.0.0.1", "port": RDT_PORT + k, "counts_per_force": 1.0e6,
                         "counts_per_torque": 1.0e6, "range": [2000.0, 2000.0, 2000.0, 1500.0, 1500.0, 1500.0],
                         # s: the group delay of the sensor's low-pass filter, how long before it arrives a
                         # reading stands for (null: half a loop period, a mean over one, as the emulator's)
                         "filter_delay": None}
        drives[name] = {"host": "127.0.0.1", "port": 50152 + k,
                        "counts_per_unit": side.counts_per_unit.tolist(), "zero_offset": side.zero_offset.tolist(),
                        "max_velocity": [float(P.aux.velocity)] + [float(v) for v in P.leg_velocity],
                        "max_acceleration": list(ACCELERATION[name]), "max_jerk": list(JERK[name]),
                        "max_following_error": list(FOLLOWING_ERROR)}
    return {
        "rate": 250.0,            # Hz: the loop (sample -> command)
        "duration": None,         # s: the run's length (null: until stopped; --duration overrides)
        "layout": None,           # a lab layout YAML (null: the shipped one)
        "start": "docking",       # docking: move to the docking run's start pose first; current: start where they are
        "tare_samples": 100,      # readings averaged by the tare
        "identify_duration": 40.0,  # s of excitation when docking.payload is identified (instead of the tare)
        "identify_reject": 6.0,   # the fit leaves out samples beyond this many robust standard deviations
                                  # (a drive's jolt on a late setpoint; null: keep every sample)
        "watchdog_ticks": 3,      # periods without a sensor sample or a drive's answer before a hold
        "lateness_ticks": 5,      # periods a tick may wake late before a hold: the drives run on along their
                                  # last segment for about as long, then stop on their own, and the sensors
                                  # read that stop as a push (null: no limit; its ticks run back to back)
        "wait": "sleep",          # between ticks: sleep (shares the core), hybrid (sleep, then spin the last
                                  # 0.5 ms: a punctual wake-up) or spin (a core of its own; steadier)
        "realtime": 0,            # SCHED_FIFO priority of the runtime and the emulator (1..99; 0: none)
        "cpus": None,             # CPUs the runtime's loop runs on, e.g. [1] (null: any); its log's writer the others
        "docking": dock,          # the simulated physics (the keys of rss-pin dock's config)
        "sensors": sensors,       # ATI Net F/T RDT over UDP
        "drives": drives,         # the rss_pin drive protocol over UDP
        "operator": {"host": "127.0.0.1", "chaser": 50160, "target": 50161, "max_force": 500.0, "max_torque": 200.0,
                     # a 3Dconnexion SpaceMouse (pyspacemouse) for one side's spacecraft; side null: none
                     "spacemouse": {"side": None, "max_force": 100.0, "max_torque": 30.0, "deadband": 0.05,
                                    "timeout": 0.5, "deadman": False}},
        "control": {"host": "127.0.0.1", "port": 50170},  # resume / stop datagrams
        "log": {"flush": 1.0},    # s between the log's parts
        "emulator": {             # rss-pin lab emulate: the emulated lab's own settings
            "sensor_rate": 1000.0,  # Hz of the RDT streams
            "cpus": None,           # CPUs the emulator runs on, e.g. [0] (null: any)
            "poll": 0.0002,         # s it sleeps between looks at its sockets, as hardware listens (0: wait in select)
            "start_aux": {"slide": 0.0, "rotary": 0.0},
            "faults": {"loss": 0.0, "duplicate": 0.0, "reorder": 0.0, "seed": 0, "events": []},
        },
    }


def _host(value, key, path) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigError(path, key, value, "must be a host name or address")
    return value


def _port(value, key, path) -> int:
    p = _number(value, key, path, integer=True)
    if not 1 <= p <= 65535:
        raise ConfigError(path, key, value, "must be a port within 1..65535")
    return p


def _seven(value, key, path, *, positive=False) -> list:
    return _vector(value, key, path, 7, ", aux first", positive=positive)


def _cpus(value, key, path) -> list | None:
    """``None``, or a non-empty list of distinct CPU numbers."""
    if value is None:
        return None
    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(path, key, value, "must be a non-empty list of CPU numbers (null: any CPU)")
    cpus = [_number(x, f"{key}[{k}]", path, integer=True, nonneg=True) for k, x in enumerate(value)]
    if len(set(cpus)) != len(cpus):
        raise ConfigError(path, key, value, "lists a CPU twice")
    return [int(x) for x in cpus]


def _fraction(value, key, path) -> float:
    x = _number(value, key, path, nonneg=True)
    if x >= 1.0:
        raise ConfigError(path, key, value, "must be a fraction below 1")
    return x


def _check_event(ev, k, path) -> dict:
    w = f"emulator.faults.events[{k}]"
    if not isinstance(ev, dict):
        raise ConfigError(path, w, ev, "must be a mapping {kind, target, at, duration}")
    for key in ev:
        if key not in ("kind", "target", "at", "duration"):
            raise ConfigError(path, f"{w}.{key}", ev[key], "unknown key; expected one of kind, target, at, duration")
    _choice(ev.get("kind"), f"{w}.kind", path, FAULT_KINDS)
    targets = ("chaser", "target") if ev["kind"] == "operator_nan" else PLATFORMS
    _choice(ev.get("target"), f"{w}.target", path, targets)
    at = _number(ev.get("at"), f"{w}.at", path, nonneg=True)
    dur = _number(ev.get("duration", 0.0), f"{w}.duration", path, nonneg=True)
    return {"kind": ev["kind"], "target": ev["target"], "at": at, "duration": dur}


def lab_config(user=None, path="<config>") -> dict:
    """The checked lab configuration: the user's keys over :func:`defaults`.

    Args:
        user: A mapping, a YAML path, or ``None``: the emulated lab on 127.0.0.1.
        path: The file the mapping came from, for errors; a relative ``layout`` is read from
            beside it.

    Returns:
        The full configuration: hosts, ports, scales, limits, watchdogs and the docking block.

    Raises:
        ConfigError: A key is unknown or its value wrong, as :func:`rss_pin.simulator.config.dock_config`'s.
    """
    if isinstance(user, str | Path):
        path = Path(user)
        user = read_yaml(path) or {}
    layout = user.get("layout") if isinstance(user, dict) else None
    if layout is not None and not isinstance(layout, str):
        raise ConfigError(path, "layout", layout, "must be the path of a lab layout YAML")
    if layout is not None and path != "<config>" and not Path(layout).is_absolute():
        layout = str(Path(path).parent / layout)  # relative to the configuration's folder
    c = defaults(layout)
    # docking keys default to null in places (orbit, lab): merge them through the docking checker
    user = copy.deepcopy(user) if user is not None else {}
    if not isinstance(user, dict):
        raise ConfigError(path, "(top)", user, "must be a mapping")
    dock_user = user.pop("docking", None) or {}
    _merge(c, user, path)
    c["layout"] = layout
    if not isinstance(dock_user, dict):
        raise ConfigError(path, "docking", dock_user, "must be a mapping of rss-pin dock's keys")
    for key in _DOCK_OWN:
        if key in dock_user:
            raise ConfigError(path, f"docking.{key}", dock_user[key], f"set by the lab configuration's own {key!r}")
    c["rate"] = _number(c["rate"], "rate", path, positive=True)
    if not 10.0 <= c["rate"] <= 2000.0:
        raise ConfigError(path, "rate", c["rate"], "must be within 10..2000 Hz")
    merged = {**c["docking"], **dock_user}
    try:
        full = dock_config({**merged, "rate": c["rate"]}, path)
    except ConfigError as exc:  # name the key as the lab configuration spells it
        raise ConfigError(path, f"docking.{exc.key}", exc.value, exc.message) from None
    c["docking"] = {k: v for k, v in full.items() if k not in _DOCK_OWN}
    if c["duration"] is not None:
        c["duration"] = _number(c["duration"], "duration", path, positive=True)
    _choice(c["start"], "start", path, ("docking", "current"))
    _choice(c["wait"], "wait", path, ("sleep", "hybrid", "spin"))
    c["realtime"] = _number(c["realtime"], "realtime", path, integer=True, nonneg=True)
    if c["realtime"] > 99:
        raise ConfigError(path, "realtime", c["realtime"], "a SCHED_FIFO priority is within 1..99 (0: none)")
    c["cpus"] = _cpus(c["cpus"], "cpus", path)
    c["tare_samples"] = _number(c["tare_samples"], "tare_samples", path, integer=True, positive=True)
    c["identify_duration"] = _number(c["identify_duration"], "identify_duration", path, positive=True)
    if not 8.0 <= c["identify_duration"] <= 600.0:  # its ramps in and out take 3 s each
        raise ConfigError(path, "identify_duration", c["identify_duration"], "must be within 8..600 s")
    if c["identify_reject"] is not None:
        c["identify_reject"] = _number(c["identify_reject"], "identify_reject", path, positive=True)
        if not 3.0 <= c["identify_reject"] <= 100.0:  # below 3 a normal spread loses its tails' samples
            raise ConfigError(path, "identify_reject", c["identify_reject"], "must be within 3..100 (or null)")
    c["watchdog_ticks"] = _number(c["watchdog_ticks"], "watchdog_ticks", path, integer=True, positive=True)
    if c["lateness_ticks"] is not None:
        c["lateness_ticks"] = _number(c["lateness_ticks"], "lateness_ticks", path, integer=True, positive=True)
    ports = {}

    def port(value, key):
        p = _port(value, key, path)
        if p in ports:
            raise ConfigError(path, key, value, f"also the port of {ports[p]}")
        ports[p] = key
        return p

    lab = load_lab(layout)
    for name in PLATFORMS:
        s, w = c["sensors"][name], f"sensors.{name}"
        s["host"] = _host(s["host"], f"{w}.host", path)
        s["port"] = port(s["port"], f"{w}.port")
        s["counts_per_force"] = _number(s["counts_per_force"], f"{w}.counts_per_force", path, positive=True)
        s["counts_per_torque"] = _number(s["counts_per_torque"], f"{w}.counts_per_torque", path, positive=True)
        s["range"] = _vector(s["range"], f"{w}.range", path, 6, " [N, N m]", positive=True)
        if s["filter_delay"] is not None:
            s["filter_delay"] = _number(s["filter_delay"], f"{w}.filter_delay", path, nonneg=True)
            if s["filter_delay"] > 0.1:
                raise ConfigError(path, f"{w}.filter_delay", s["filter_delay"],
                                  "must be within 0..0.1 s (a filter's group delay, or null)")
        scale = np.repeat([s["counts_per_force"], s["counts_per_torque"]], 3)
        if (np.asarray(s["range"]) * scale).max() > INT32[1]:
            raise ConfigError(path, f"{w}.range", s["range"], "times the counts per unit does not fit int32 counts")
        d, w = c["drives"][name], f"drives.{name}"
        d["host"] = _host(d["host"], f"{w}.host", path)
        d["port"] = port(d["port"], f"{w}.port")
        for key in ("counts_per_unit", "max_velocity", "max_acceleration", "max_jerk", "max_following_error"):
            d[key] = _seven(d[key], f"{w}.{key}", path, positive=True)
        d["zero_offset"] = _seven(d["zero_offset"], f"{w}.zero_offset", path)
        side = lab.chaser if lab.chaser.platform.name == name else lab.target
        P = side.platform
        lo, hi = P.joint_limits
        cpu, zero = np.asarray(d["counts_per_unit"]), np.asarray(d["zero_offset"])
        ends = np.concatenate([zero + cpu * lo, zero + cpu * hi])
        if ends.min() < INT32[0] or ends.max() > INT32[1]:
            raise ConfigError(path, f"{w}.counts_per_unit", d["counts_per_unit"],
                              "puts an axis' range outside int32 counts (with zero_offset)")
        vmax = np.r_[P.aux.velocity, P.leg_velocity]
        if (np.asarray(d["max_velocity"]) > vmax * (1 + 1e-12)).any():
            raise ConfigError(path, f"{w}.max_velocity", d["max_velocity"],
                              f"must not exceed the URDF's speeds {vmax.tolist()}")
    o = c["operator"]
    o["host"] = _host(o["host"], "operator.host", path)
    o["chaser"], o["target"] = port(o["chaser"], "operator.chaser"), port(o["target"], "operator.target")
    o["max_force"] = _number(o["max_force"], "operator.max_force", path, positive=True)
    o["max_torque"] = _number(o["max_torque"], "operator.max_torque", path, positive=True)
    m = o["spacemouse"]
    if m["side"] not in (None, "chaser", "target"):
        raise ConfigError(path, "operator.spacemouse.side", m["side"], "must be chaser, target or null (none)")
    for key, limit in (("max_force", o["max_force"]), ("max_torque", o["max_torque"])):
        m[key] = _number(m[key], f"operator.spacemouse.{key}", path, positive=True)
        if m[key] > limit:
            raise ConfigError(path, f"operator.spacemouse.{key}", m[key], f"must not exceed operator.{key} ({limit:g})")
    m["deadband"] = _number(m["deadband"], "operator.spacemouse.deadband", path, nonneg=True)
    if m["deadband"] >= 1.0:
        raise ConfigError(path, "operator.spacemouse.deadband", m["deadband"], "must be below 1 (full deflection)")
    m["timeout"] = _number(m["timeout"], "operator.spacemouse.timeout", path, positive=True)
    if not isinstance(m["deadman"], bool):
        raise ConfigError(path, "operator.spacemouse.deadman", m["deadman"], "must be true or false")
    k = c["control"]
    k["host"] = _host(k["host"], "control.host", path)
    k["port"] = port(k["port"], "control.port")
    c["log"]["flush"] = _number(c["log"]["flush"], "log.flush", path, positive=True)
    if c["log"]["flush"] > 1.0:
        raise ConfigError(path, "log.flush", c["log"]["flush"], "must be at most 1 s (a kill -9 loses at most that)")
    e = c["emulator"]
    e["cpus"] = _cpus(e["cpus"], "emulator.cpus", path)
    e["sensor_rate"] = _number(e["sensor_rate"], "emulator.sensor_rate", path, positive=True)
    if not 10.0 <= e["sensor_rate"] <= 5000.0:
        raise ConfigError(path, "emulator.sensor_rate", e["sensor_rate"], "must be within 10..5000 Hz")
    e["poll"] = _number(e["poll"], "emulator.poll", path, nonneg=True)
    if e["poll"] > 0.01:
        raise ConfigError(path, "emulator.poll", e["poll"], "must be at most 0.01 s (0: wait in select)")
    for name in PLATFORMS:
        e["start_aux"][name] = _number(e["start_aux"][name], f"emulator.start_aux.{name}", path)
    f = e["faults"]
    for key in ("loss", "duplicate", "reorder"):
        f[key] = _fraction(f[key], f"emulator.faults.{key}", path)
    f["seed"] = _number(f["seed"], "emulator.faults.seed", path, integer=True, nonneg=True)
    if not isinstance(f["events"], list):
        raise ConfigError(path, "emulator.faults.events", f["events"], "must be a list")
    f["events"] = [_check_event(ev, i, path) for i, ev in enumerate(f["events"])]
    return c


def dump(config: dict) -> str:
    """A configuration as the YAML ``rss-pin lab config`` prints, with a header of comments.

    Args:
        config: The configuration.

    Returns:
        The YAML text.
    """
    import yaml

    head = ("# rss-pin lab configuration: the emulated lab on 127.0.0.1, every key at its default.\n"
            "# Run `rss-pin lab emulate LAB.yaml` and `rss-pin lab run LAB.yaml --log RUN.parquet`.\n"
            "# Units SI; the drives' lists are per axis, aux first then legs 1..6 (m, or rad for the rotary aux).\n")
    return head + yaml.safe_dump(config, sort_keys=False, default_flow_style=None, width=110)


def layout(config: dict) -> Lab:
    """The configuration's lab layout, each platform's encoder scales those of its drives.

    Args:
        config: A checked configuration.

    Returns:
        The layout.
    """
    lab = load_lab(config["layout"])
    sides = {}
    for s in SIDES:
        side = lab.side(s)
        d = config["drives"][side.platform.name]
        sides[s] = dataclasses.replace(side, counts_per_unit=np.asarray(d["counts_per_unit"], float),
                                       zero_offset=np.asarray(d["zero_offset"], float))
    return dataclasses.replace(lab, chaser=sides["chaser"], target=sides["target"])


def set_affinity(cpus, out=None) -> list | None:
    """Run the calling thread, and the threads it starts from now on, on some CPUs.

    Args:
        cpus: The CPUs (``None``: leave it as it is).
        out: Where to say that the system refused them (``print``-like).

    Returns:
        The CPUs it now runs on, or ``None`` where the system refuses them (a CPU it does not have,
        or one outside the process's cpuset).
    """
    import os

    if cpus is None:
        return None
    try:
        os.sched_setaffinity(0, cpus)
        return sorted(os.sched_getaffinity(0))
    except (OSError, ValueError, AttributeError) as exc:
        if out is not None:
            out(f"CPUs {list(cpus)} refused ({exc}); running on any CPU", flush=True)
        return None


def set_normal(pid: int = 0) -> None:
    """Run a process at normal priority (``SCHED_OTHER``), where the system has the call.

    Args:
        pid: The process (0: this one).
    """
    import os

    try:
        if os.sched_getscheduler(pid) != os.SCHED_OTHER:
            os.sched_setscheduler(pid, os.SCHED_OTHER, os.sched_param(0))
    except (OSError, AttributeError):  # (not Linux)
        pass


def set_realtime(priority: int, out=None) -> bool:
    """Run this process under ``SCHED_FIFO``.

    Args:
        priority: The priority (0: leave it).
        out: Where to say that the system refused it (``print``-like).

    Returns:
        Whether it runs under ``SCHED_FIFO`` now: ``False`` where the system refuses (no
        CAP_SYS_NICE, no ``ulimit -r``).
    """
    import os

    if not priority:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return True
    except (PermissionError, OSError, AttributeError) as exc:
        if out is not None:
            out(f"realtime priority {priority} refused ({exc}); running at normal priority", flush=True)
        return False
