"""``rss-pin compare``: every scenario x strategy x platform, with figures and a report table."""

from __future__ import annotations

import json
import math
import os
from contextlib import ExitStack
from pathlib import Path

from ..platform.model import load_platform
from ..plots import run_figure
from ..solvers import STRATEGIES
from .scenarios import SCENARIOS, make_scenario
from .sim import run

REPORT_COLUMNS = ("platform", "scenario", "strategy", "reach", "max_abs_e", "settling_time", "drift_position",
                  "min_leg_margin", "time_saturated")


def _fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _one(task):
    pname, scen, strat, dt = task
    log = run(load_platform(pname), scen, strat, dt)
    step = max(1, len(log.data) // 2000)  # figures need no more than ~2000 points
    log.data = log.data[::step]
    return task, log


def compare(out_dir, dt: float = 4e-3, platforms=("slide", "rotary"), scenarios=SCENARIOS,
            strategies=tuple(STRATEGIES), progress: bool = True, workers: int | None = None,
            scheduler: str | None = None) -> list[dict]:
    """Run every platform x scenario x strategy as Dask tasks, and write the figures and the report.

    Args:
        out_dir: The folder: ``<platform>_<scenario>.png``, ``report.md`` and ``report.json``.
        dt: The tick [s].
        platforms: The platforms' names.
        scenarios: The scenarios' names.
        strategies: The strategies' names.
        progress: Print a progress bar.
        workers: The local cluster's processes (default: one per core; 0: serially here).
        scheduler: The address of a Dask cluster to use instead.

    Returns:
        One row of metrics a run.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plats = {name: load_platform(name) for name in platforms}
    tasks = [(p, sc, st, dt) for p in platforms for sc in scenarios for st in strategies]
    ticks = {t: int(round(make_scenario(t[1], plats[t[0]]).duration / dt)) for t in tasks}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sum(ticks.values()), unit="tick", unit_scale=True, desc="compare", mininterval=0.5)
    logs = {}
    order = sorted(tasks, key=lambda t: -ticks[t])  # longest first, so the workers finish together
    with ExitStack() as stack:
        if workers == 0:
            results = map(_one, order)
        else:
            from distributed import as_completed

            from ..sweep.runner import dask_client

            client = stack.enter_context(dask_client(scheduler, workers or min(len(tasks), os.cpu_count() or 1)))
            futures = [client.submit(_one, t, pure=False, retries=2) for t in order]
            results = (f.result() for f in as_completed(futures))
        for task, log in results:
            logs[task] = log
            if bar:
                bar.update(ticks[task])
    if bar:
        bar.close()
    rows = []
    for pname in platforms:
        for scen in scenarios:
            group = [logs[(pname, scen, st, dt)] for st in strategies]
            rows += [{"platform": pname, "scenario": scen, "strategy": lg.strategy, **lg.metrics} for lg in group]
            run_figure(group, out / f"{pname}_{scen}.png", f"{pname}: {scen}")
    (out / "report.json").write_text(json.dumps(rows, indent=1))
    lines = ["| " + " | ".join(REPORT_COLUMNS) + " |", "|" + "---|" * len(REPORT_COLUMNS)]
    lines += ["| " + " | ".join(_fmt(r.get(c)) for c in REPORT_COLUMNS) + " |" for r in rows]
    (out / "report.md").write_text(
        "# Allocation strategies: every scenario x strategy x platform\n\n"
        "reach: range of the payload coordinate the scenario moves (x or yaw; y or z for the sweeps) [m or rad]; "
        "max_abs_e: largest |e|; settling_time: from when |e| <= 0.005 for good [s]; drift_position: "
        "payload from forward kinematics of the commanded legs vs the applied twists [m]; min_leg_margin: "
        "closest any leg came to a stroke end [m]; time_saturated [s].\n\n" + "\n".join(lines) + "\n")
    return rows
