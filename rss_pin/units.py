"""The units of the figures rss_pin's summaries report, so that a summary in JSON says them.

Each table maps a summary's key to its unit: ``"1"`` for a ratio, ``"count"`` for a whole number.
:func:`with_units` adds a ``units`` map for the keys a summary holds.
"""

from __future__ import annotations

import math

#: a docking's summary (:func:`rss_pin.simulator.summary.summarise`, :func:`~rss_pin.simulator.loop.dock`)
DOCK = {
    "restitution": "1", "restitution_ideal": "1", "restitution_normal": "1", "restitution_normal_ideal": "1",
    "momentum_before": "kg m/s", "momentum_after": "kg m/s", "energy_before": "J", "energy_after": "J",
    "lever_chaser": "m", "lever_target": "m", "normal": "1 (a unit vector in {L})",
    "after": "m/s, rad/s ([v; w] in {L})", "ideal_after": "m/s, rad/s ([v; w] in {L})",
    "impulse_apart": "1 (a share of the impulse)", "contact_duration": "s", "peak_force": "N",
    "saturated_ticks": "count", "dropped_samples": "count", "delay": "s", "delay_measured": "s", "rate": "Hz",
    "stiffness": "N/m (N/m^n for a power law)", "damping": "N s/m (N s/m^(n+1) for a power law)",
    "leg_force_peak": "N", "contacts": "count",
}

#: a docking configuration's keys (:data:`rss_pin.simulator.config.DEFAULTS`), for axes and tables;
#: a vector's element takes its own (``chaser.velocity[0]`` m/s, ``chaser.velocity[3]`` rad/s)
DOCK_CONFIG = {
    "rate": "Hz", "duration": "s", "delay": "s", "servo_lag": "s", "servo_bandwidth": "Hz",
    "servo_damping_ratio": "1", "jitter": "s", "sensor_filter": "Hz", "sensor_rate": "Hz", "delay_known": "s",
    "orbit.mean_motion": "rad/s", "contact.stiffness": "N/m", "contact.damping": "N s/m", "contact.gap": "m",
    "contact.offset": "m", "contact.friction": "1", "contact.exponent": "1", "contact.depth": "m",
    "contact.restitution": "1", "contact.slip": "m/s",
    **{f"{s}.{k}": u for s in ("chaser", "target") for k, u in
       (("mass", "kg"), ("inertia", "kg m^2"), ("velocity", ("m/s",) * 3 + ("rad/s",) * 3),
        ("wrench", ("N",) * 3 + ("N m",) * 3), ("max_force", "N"), ("max_torque", "N m"))},
}


def unit_of(key: str, table: dict) -> str | None:
    """The unit of a configuration key or a summary's figure, a vector's element included.

    Args:
        key: ``contact.stiffness``, ``chaser.velocity[0]``, ``peak_force``, ...
        table: Key to unit (a vector's: one unit, or one an element).

    Returns:
        The unit, or ``None`` when the table does not know the key.
    """
    name, _, rest = key.partition("[")
    unit = table.get(name)
    if isinstance(unit, tuple):
        index = rest.rstrip("]")
        return unit[int(index)] if index.isdigit() and int(index) < len(unit) else ", ".join(dict.fromkeys(unit))
    return unit


def label(key: str, table: dict) -> str:
    """An axis' label: the key and its unit, ``contact.stiffness [N/m]`` (the key alone without one).

    Args:
        key: The key.
        table: Key to unit (:func:`unit_of`).

    Returns:
        The label.
    """
    unit = unit_of(key, table)
    return key if unit is None else f"{key} [{unit}]"


#: a lab run's summary (:class:`rss_pin.hardware.runtime.LabRuntime`)
LAB = {
    "ticks": "count", "rate": "Hz", "compute_median_us": "us", "compute_p99_us": "us", "lateness_median_us": "us",
    "lateness_p99_us": "us", "lateness_max_us": "us", "missed_deadlines": "count",
    "commands_late_at_drives": "count", "bias": "N, N m ([f; tau] in {S})",
}

#: an identification's result (``rss-pin identify``)
IDENTIFY = {"mass": "kg", "com": "m (in {S})", "inertia": "kg m^2 (about the centre of mass, {S} axes)",
            "force_bias": "N", "torque_bias": "N m"}


def simulate(kind: str) -> dict:
    """The units of ``rss-pin simulate``'s metrics on a platform whose aux axis is ``kind``.

    Args:
        kind: ``prismatic`` (the slide's, metres) or ``revolute`` (the rotary's, radians).

    Returns:
        The table.
    """
    u = "m" if kind == "prismatic" else "rad"
    return {"ticks": "count", "reach": u, "max_abs_e": u, "final_abs_e": u, "settling_time": "s",
            "drift_position": "m", "drift_rotation": "rad", "min_leg_margin": "m", "time_saturated": "s",
            "final_aux": u, "final_plat": u, "combined_reach": u, "reach_fraction": "1"}


def with_units(summary: dict, table: dict) -> dict:
    """``summary`` with a ``units`` map of the keys it holds that ``table`` knows, and every
    figure with no value (a non-finite float, at any depth) ``None``: JSON has no NaN.

    Args:
        summary: A summary (changed in place).
        table: Key to unit.

    Returns:
        ``summary``.
    """
    for k, v in summary.items():
        summary[k] = _nulls(v)
    summary["units"] = {k: table[k] for k in summary if k in table}
    return summary


def _nulls(value):
    """``value`` with its non-finite floats ``None`` (dicts and lists gone through)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _nulls(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_nulls(v) for v in value)
    return value


__all__ = ["DOCK", "DOCK_CONFIG", "IDENTIFY", "LAB", "label", "simulate", "unit_of", "with_units"]
