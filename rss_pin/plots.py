"""Figures of the allocation runs, in the manner of the paper's Figs. 3-10."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_figure(logs, path, title: str) -> Path:
    """A scenario's figure: aux and platform workspace use, error e, and the payload coordinate, a line a strategy.

    Args:
        logs: The runs' logs, one a strategy.
        path: The PNG file.
        title: The figure's title.

    Returns:
        The path written.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True, constrained_layout=True)
    # a style a strategy (colour, dash, width), drawn widest first: strategies that agree (equal on
    # pinv) overlap, and each stays visible through the others
    styles = [("-", 3.2), ("--", 2.4), ("-.", 1.8), (":", 1.6), ((0, (5, 1, 1, 1, 1, 1)), 1.2), ("-", 0.8)]
    for n, log in enumerate(logs):
        t = log.column("t")
        lbl = log.strategy
        ls, lw = styles[n % len(styles)]
        kw = {"label": lbl, "ls": ls, "lw": lw, "zorder": 2 + n}
        axes[0, 0].plot(t, log.column("ws_aux"), **kw)
        axes[0, 1].plot(t, log.column("ws_plat"), **kw)
        axes[1, 0].plot(t, log.column("e"), **kw)
        rot = log.platform == "rotary"
        if log.scenario in ("sweep-y", "sweep-z"):
            coord, name = log.column("ee_" + log.scenario[-1]), f"payload {log.scenario[-1]} [m]"
        elif rot:
            coord, name = np.unwrap(log.column("ee_yaw")), "payload yaw [rad]"
        else:
            coord, name = log.column("ee_x"), "payload x [m]"
        axes[1, 1].plot(t, coord, **kw)
        axes[1, 1].set_ylabel(name)
    axes[0, 0].set_ylabel("ws_aux (aux position in its range, -1..1)")
    axes[0, 1].set_ylabel("ws_plat (hexapod in its exact interval, -1..1)")
    axes[1, 0].set_ylabel(f"strategy error e [{'rad' if logs and logs[0].platform == 'rotary' else 'm'}]")
    axes[1, 0].set_yscale("symlog", linthresh=1e-3)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
