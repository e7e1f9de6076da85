"""The figures of a sweep: a heat map for every pair of numeric grid axes, and the best points.

For each pair of grid axes with numbers (at least two values each), the job's main figure
(:attr:`~rss_pin.sweep.jobs.Job.figure`) averaged over the other numeric axes, one panel for each
combination of the non-numeric axes (a compensation method, a strategy). ``best.md`` lists the
points with the lowest figure.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from .jobs import JOBS


def _numeric(values) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values) and len(set(values)) >= 2


def _value(row, figure):
    v = row.get(figure)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else math.nan


def sweep_maps(rows: list[dict], sweep, out_dir) -> list[Path]:
    """Write the heat maps (PNG) and ``best.md`` into ``out_dir``; return the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figure = JOBS[sweep.job].figure
    axes = {a.key: a for a in sweep.grid}
    numeric = [k for k, a in axes.items() if _numeric(a.values)]
    other = [k for k, a in axes.items() if k not in numeric and len(set(map(str, a.values))) >= 2]
    written = []
    panels = list(itertools.product(*(list(dict.fromkeys(map(str, axes[k].values))) for k in other))) or [()]
    for xa, ya in itertools.combinations(numeric, 2):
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
        fig, grid = plt.subplots(1, len(panels), figsize=(3.6 * len(panels) + 1.2, 3.8), squeeze=False,
                                 layout="constrained", sharey=True)
        for k, (ax, panel, Z) in enumerate(zip(grid[0], panels, maps, strict=True)):
            im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis", norm=norm)
            ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs], rotation=45)
            ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys])
            for i, j in itertools.product(range(len(ys)), range(len(xs))):
                if not math.isnan(Z[i, j]):
                    ax.text(j, i, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
            ax.set_xlabel(xa)
            if k == 0:
                ax.set_ylabel(ya)
            ax.set_title(", ".join(f"{k}={v}" for k, v in zip(other, panel, strict=True)) or figure, fontsize=9)
        fig.colorbar(im, ax=list(grid[0]), label=figure)
        path = out / f"{figure}_{ya}_over_{xa}.png".replace(".", "_").replace("_png", ".png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    keys = sweep.keys
    ranked = sorted(rows, key=lambda r: (math.isnan(_value(r, figure)), _value(r, figure)))
    lines = [f"# Best points of the {sweep.job} sweep by {figure} (lowest first)", "",
             "| " + " | ".join([*keys, figure, "error"]) + " |", "|" + "---|" * (len(keys) + 2)]
    for r in ranked[:10]:
        cells = [*(r.get(k) for k in keys), r.get(figure), r.get("error") or ""]
        lines.append("| " + " | ".join(f"{c:.4g}" if isinstance(c, float) else str(c) for c in cells) + " |")
    best = out / "best.md"
    best.write_text("\n".join(lines) + "\n")
    written.append(best)
    return written
