"""Closed-loop simulation of a scenario with a strategy, run logs and their figures of merit.

:func:`run` drives a :class:`~rss_pin.allocation.controller.Controller` through a
:class:`~rss_pin.allocation.scenarios.Scenario` and returns a :class:`RunLog`: one row per tick with
the columns of :data:`COLUMNS` (``plat_*`` is {P} relative to its neutral pose in {C}; ``ee_*`` the
payload {P} in {0}, aux included; angles in radians, yaw continuous through +-pi) and the run's
metrics. Every tick the
commanded leg lengths are also taken through forward kinematics, independently of the
controller's own bookkeeping, to measure how far the payload really is from where the applied
twists put it (``drift_*``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import save_log
from ..platform.kinematics import ForwardKinematics
from ..platform.model import Platform
from ..spatial import in_range, matrix_to_rpy_batch
from .controller import Controller
from .scenarios import Scenario, make_scenario

COLUMNS = (["t", "aux", "aux_rate"] + [f"plat_{c}" for c in ("x", "y", "z", "roll", "pitch", "yaw")]
           + [f"ee_{c}" for c in ("x", "y", "z", "roll", "pitch", "yaw")] + [f"l{i}" for i in range(1, 7)]
           + ["e", "ws_plat", "ws_aux", "saturated", "scale"]
           + [f"cmd_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")])
SETTLE_E = 0.005
MAX_TICKS = 5e6  # a run longer than this is a mistake (its log alone would take gigabytes)


@dataclass
class RunLog:
    """A run: ``data`` (ticks x len(COLUMNS)), the metrics, and what produced it."""

    platform: str
    scenario: str
    strategy: str
    dt: float
    data: np.ndarray
    metrics: dict = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        """One column of the log by name.

        Args:
            name: A name of :data:`COLUMNS`.

        Returns:
            The column, one value a tick.
        """
        return self.data[:, COLUMNS.index(name)]

    def save(self, path) -> Path:
        """Save the log (:func:`~rss_pin.io.save_log`), its header in a Parquet file's metadata.

        Args:
            path: The file: CSV, or Parquet when it ends in ``.parquet``.

        Returns:
            The path written.
        """
        return save_log(path, COLUMNS, self.data, self.header())

    def header(self) -> dict:
        """What a saved log keeps beside its table.

        Returns:
            ``{"platform", "scenario", "strategy", "dt", "metrics"}``.
        """
        return {"platform": self.platform, "scenario": self.scenario, "strategy": self.strategy,
                "dt": self.dt, "metrics": self.metrics}


def _reach_coordinate(log_cols, scen: Scenario, revolute: bool) -> np.ndarray:
    if scen.reach == "y":
        return log_cols["ee_y"]
    if scen.reach == "z":
        return log_cols["ee_z"]
    return np.unwrap(log_cols["ee_yaw"]) if revolute else log_cols["ee_x"]


def run(platform: Platform, scenario, strategy="workspace", dt: float = 1e-3, *, duration: float | None = None,
        path=None, check_fk: bool = True, progress=None, view=None, **controller_args) -> RunLog:
    """Simulate a scenario with a strategy, a tick at a time.

    Args:
        platform: The platform.
        scenario: A scenario's name or a :class:`~rss_pin.allocation.scenarios.Scenario`.
        strategy: The allocation strategy's name.
        dt: The tick [s].
        duration: The scenario's length [s] (default: its own).
        path: A twist or wrench CSV file, for the scenarios that read one.
        check_fk: Check each tick's legs against forward kinematics.
        progress: Called with 1000 every 1000 ticks (a progress bar's ``update``).
        view: A :class:`~rss_pin.viz.live.LiveView` given each tick's row as it is logged.
        **controller_args: Passed to :class:`~rss_pin.allocation.controller.Controller`.

    Returns:
        The run's log and its metrics.

    Raises:
        OutOfRangeError: ``dt`` or the number of ticks is out of range.
        ChoiceError: The scenario or the strategy is unknown.
    """
    P = platform
    dt = in_range(dt, "dt", 0.0, 1.0, open_lower=True)
    scen = scenario if isinstance(scenario, Scenario) else make_scenario(scenario, P, duration, path)
    in_range(dt, "dt", 0.0, scen.duration, open_lower=True)  # at least one tick
    in_range(scen.duration / dt, "duration / dt (ticks)", 1.0, MAX_TICKS)
    ctl = Controller(P, strategy, dt, aux=scen.aux0, offset=scen.offset0, **controller_args)
    n = int(round(scen.duration / dt))
    data = np.empty((n + 1, len(COLUMNS)))
    fk = ForwardKinematics(P)
    rotations = np.empty((n + 1, 2, 3, 3))  # {P} in {C}, payload in {0}
    ref_p = ctl.pw.copy()
    drift_p = drift_r = 0.0
    h0 = (ctl.ctx.h, ctl.ctx.hi, ctl.aux)

    def record(k, t, res_legs, aux, aux_rate, p, R, pw, Rw, e, ws_plat, ws_aux, sat, scale, cmd):
        row = data[k]
        row[0], row[1], row[2] = t, aux, aux_rate
        row[3:6] = p - P.neutral_position
        row[9:12] = pw
        row[15:21] = res_legs
        row[21], row[22], row[23], row[24], row[25] = e, ws_plat, ws_aux, float(sat), scale
        row[26:32] = cmd
        rotations[k, 0] = R @ P.neutral_rotation.T
        rotations[k, 1] = Rw
        if view is not None:
            view.push(row)

    c = ctl.ctx
    record(0, 0.0, c.lengths, ctl.aux, 0.0, ctl.p, ctl.R, ctl.pw, ctl.Rw, c.ws_plat - c.ws_aux, c.ws_plat,
           c.ws_aux, False, 1.0, np.zeros(6))
    for k in range(1, n + 1):
        t = (k - 1) * dt
        cmd = scen.command(t)
        res = ctl.step(operator_input=cmd) if scen.kind == "wrench" else ctl.step_twist(cmd)
        record(k, k * dt, res.legs, res.aux, res.aux_rate, res.p, res.R, res.ee_position, res.ee_rotation,
               res.e, res.ws_plat, res.ws_aux, res.saturated, res.scale, res.command)
        ref_p = ref_p + res.twist[:3] * dt
        if check_fk:
            p_fk, R_fk = fk.solve(res.legs, check=False)  # a measurement: limits are the controller's job
            pw_fk, Rw_fk = P.world_pose(res.aux, p_fk, R_fk)
            drift_p = max(drift_p, float(np.abs(pw_fk - ref_p).max()))
            drift_r = max(drift_r, float(np.linalg.norm(Rw_fk - res.ee_rotation)))
        if progress is not None and k % 1000 == 0:
            progress(1000)
    data[:, 6:9] = matrix_to_rpy_batch(rotations[:, 0])
    data[:, 12:15] = matrix_to_rpy_batch(rotations[:, 1])
    # yaw continuous through +-pi (the rotary platform turns up to two turns each way)
    data[:, 8] = np.unwrap(data[:, 8])
    data[:, 14] = np.unwrap(data[:, 14])
    log = RunLog(P.name, scen.name, ctl.strategy.name, dt, data)
    log.metrics = _metrics(log, scen, P, h0, drift_p if check_fk else math.nan, drift_r if check_fk else math.nan)
    return log


def _metrics(log: RunLog, scen: Scenario, P: Platform, h0, drift_p: float, drift_r: float) -> dict:
    cols = {c: log.data[:, k] for k, c in enumerate(COLUMNS)}
    revolute = P.aux.kind == "revolute"
    coord = _reach_coordinate(cols, scen, revolute)
    L = log.data[:, 15:21]
    margin = np.minimum(L - P.length_min, P.length_max - L).min()
    e = np.abs(cols["e"])
    above = np.flatnonzero(e > SETTLE_E)
    settled = above.size == 0 or above[-1] < len(e) - 1
    settling = float(cols["t"][above[-1] + 1]) if above.size and settled else (0.0 if settled else None)
    m = {
        "reach": float(coord.max() - coord.min()),
        "max_abs_e": float(e.max()),
        "final_abs_e": float(e[-1]),
        "settling_time": settling,
        "drift_position": drift_p,
        "drift_rotation": drift_r,
        "min_leg_margin": float(margin),
        "time_saturated": float(cols["saturated"].sum() * log.dt),
        "final_aux": float(cols["aux"][-1]),
        "final_plat": float(cols["plat_x"][-1] if not revolute else cols["plat_yaw"][-1]),
    }
    if scen.name in ("const-velocity", "const-acceleration"):
        h_start, hi_start, aux_start = h0
        m["combined_reach"] = float((P.aux.upper - aux_start) + (hi_start - h_start))
        m["reach_fraction"] = m["reach"] / m["combined_reach"]
    return m
