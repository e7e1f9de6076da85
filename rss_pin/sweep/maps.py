"""The figures of a sweep: a heat map for every pair of numeric grid axes, and the best points.

For each figure of the sweep (``figures:``, default the job's main one,
:attr:`~rss_pin.sweep.jobs.Job.figure`) and each pair of grid axes with numbers (at least two
values each), the figure averaged over the other numeric axes, its axes labelled with their units, one panel for each
combination of the non-numeric axes (a compensation method, a strategy). ``best.md`` lists the
points with the lowest figure; for a docking sweep over ``compensation``, ``methods.md`` sets each
method's restitution error beside the others' in every case.
"""

from __future__ import annotations

import itertools
import math
import warnings
from pathlib import Path

import numpy as np

from ..units import label
from .jobs import JOBS

PANELS_PER_ROW = 4
MAX_COLUMNS = 8  # a small multiple's columns, at most (more: wrapped in rows of PANELS_PER_ROW)


def _numeric(values) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values) and len(set(values)) >= 2


def _value(row, figure):
    v = row.get(figure)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else math.nan


def sweep_maps(rows: list[dict], sweep, out_dir) -> list[Path]:
    """Write the sweep's heat maps (PNG) and ``best.md``.

    Args:
        rows: The sweep's result rows.
        sweep: The sweep (its axes and its job's figure).
        out_dir: The folder.

    Returns:
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    job = JOBS[sweep.job]
    figures = list(getattr(sweep, "figures", None) or [job.figure])
    axes = {a.key: a for a in sweep.grid}
    numeric = [k for k, a in axes.items() if _numeric(a.values)]
    other = [k for k, a in axes.items() if k not in numeric and len(set(map(str, a.values))) >= 2]
    written = []
    panels = list(itertools.product(*(list(dict.fromkeys(map(str, axes[k].values))) for k in other))) or [()]
    if len(numeric) < 2:
        vectors = [k for k, a in axes.items() if any(isinstance(v, list) for v in a.values)]
        if vectors:  # (a whole vector is no number to map: its elements are, chaser.velocity[0])
            warnings.warn(f"sweep: no heat map of {', '.join(vectors)}: a vector axis is not numeric; sweep its "
                          f"elements instead ({vectors[0]}[0], ...)", stacklevel=2)
    for figure in figures:
        for xa, ya in itertools.combinations(numeric, 2):
            written.append(_heat_map(plt, (LogNorm, Normalize), rows, figure, xa, ya, axes, other, panels, job.units,
                                     out))
    keys = sweep.keys
    figure = figures[0]
    ranked = sorted(rows, key=lambda r: (math.isnan(_value(r, figure)), _value(r, figure)))
    lines = [f"# Best points of the {sweep.job} sweep by {figure} (lowest first)", "",
             "| " + " | ".join([*keys, figure, "error"]) + " |", "|" + "---|" * (len(keys) + 2)]
    for r in ranked[:10]:
        cells = [*(r.get(k) for k in keys), r.get(figure), r.get("error") or ""]
        lines.append("| " + " | ".join(f"{c:.4g}" if isinstance(c, float) else str(c) for c in cells) + " |")
    best = out / "best.md"
    best.write_text("\n".join(lines) + "\n")
    written.append(best)
    if sweep.job == "dock" and "compensation" in axes and len(set(axes["compensation"].values)) >= 2:
        written.append(method_table(rows, sweep, out / "methods.md"))
    return written


def _heat_map(plt, norms, rows, figure, xa, ya, axes, other, panels, units, out) -> Path:
    """One figure's heat map over two numeric axes, a panel for each combination of the others."""
    LogNorm, Normalize = norms
    xs, ys = sorted(set(axes[xa].values)), sorted(set(axes[ya].values))
    maps = []
    for panel in panels:
        sel = [r for r in rows if all(str(r.get(k)) == v for k, v in zip(other, panel, strict=True))]
        Z = np.full((len(ys), len(xs)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                vals = [_value(r, figure) for r in sel if r.get(xa) == xv and r.get(ya) == yv]
                vals = [v for v in vals if not math.isnan(v)]
                if vals:
                    Z[i, j] = float(np.mean(vals))
        maps.append(Z)
    # one colour scale for every panel, so that the panels compare; logarithmic when the figure
    # is positive and spans decades (a restitution error of 1e-5 beside 1)
    finite = np.concatenate([Z[np.isfinite(Z)] for Z in maps]) if maps else np.array([])
    norm = None
    if finite.size and finite.min() > 0 and finite.max() / finite.min() > 100:
        norm = LogNorm(finite.min(), finite.max())
    elif finite.size:
        norm = Normalize(finite.min(), finite.max())
    # small multiples: a row for each value of the first other axis (a method), a column for each
    # case of the rest, each named once, on its row's left and its column's top; without other
    # axes to lay out so, rows of at most PANELS_PER_ROW
    first = len(set(panel[0] for panel in panels)) if other else 1
    grid_like = len(other) >= 2 and len(panels) // first <= MAX_COLUMNS
    ncols = len(panels) // first if grid_like else min(PANELS_PER_ROW, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(3.6 * ncols + 1.2, 3.4 * nrows + 0.6), squeeze=False,
                             layout="constrained", sharey=True)
    cells = list(grid.flat)
    for ax in cells[len(panels):]:
        ax.set_axis_off()
    for k, (ax, panel, Z) in enumerate(zip(cells, panels, maps, strict=False)):
        im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs], rotation=45)
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys])
        for i, j in itertools.product(range(len(ys)), range(len(xs))):
            if not math.isnan(Z[i, j]):  # (dark text on viridis' bright end, light on its dark)
                shade = float(norm(Z[i, j])) if norm is not None else 0.0
                ax.text(j, i, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=7, color="k" if shade > 0.6 else "w")
        ax.set_xlabel(label(xa, units))
        if grid_like:
            if k % ncols == 0:
                ax.set_ylabel(f"{other[0]} = {panel[0]}\n{label(ya, units)}", fontsize=9)
            if k < ncols:
                ax.set_title("\n".join(f"{o} = {v}" for o, v in zip(other[1:], panel[1:], strict=True)), fontsize=8)
        else:
            if k % ncols == 0:
                ax.set_ylabel(label(ya, units))
            ax.set_title(", ".join(f"{o} = {v}" for o, v in zip(other, panel, strict=True)) or figure, fontsize=8)
    fig.colorbar(im, ax=cells, label=label(figure, units))
    name = f"{figure}_{ya}_over_{xa}".replace(".", "_").replace("[", "_").replace("]", "")
    path = out / f"{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def method_table(rows: list[dict], sweep, path) -> Path:
    """Write ``path``: a Markdown table of a docking sweep with a row for each case (every
    combination of the grid's other axes) and a column for each compensation method, its cells
    the signed restitution error against the case's continuous ideal.

    Args:
        rows: The sweep's results (:func:`~rss_pin.sweep.runner.run_sweep`'s rows).
        sweep: The sweep (its grid names the axes).
        path: The file to write.

    Returns:
        ``path``.
    """
    methods = list(dict.fromkeys(next(a for a in sweep.grid if a.key == "compensation").values))
    others = [a.key for a in sweep.grid if a.key != "compensation" and len(set(map(str, a.values))) >= 2]
    cases = {}
    for r in rows:
        case = tuple(str(r.get(k)) for k in others)
        cases.setdefault(case, {})[r.get("compensation")] = r
    head = [*others, "ideal", *methods]
    lines = [f"# Restitution error, e - e_ideal, by method ({len(cases)} cases)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case, by in cases.items():
        ideal = next((r.get("restitution_ideal") for r in by.values() if r.get("restitution_ideal") is not None), None)
        cells = [*case, "-" if ideal is None else f"{ideal:.4f}"]
        for m in methods:
            err = by.get(m, {}).get("restitution_error")
            cells.append("-" if err is None else f"{err:+.4f}")
        lines.append("| " + " | ".join(cells) + " |")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path
