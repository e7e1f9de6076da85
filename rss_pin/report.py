"""The workspace report of ``make demo``: figures and the reachable box, written to a folder."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .model import load_platform
from .workspace import PLAT_MAX, box_reachable, eq5_interval, largest_box_scale, workspace_map


def _tilt_reach(platform, axis: int, step: float = math.radians(0.25)) -> float:
    """Largest angle about one axis (roll 0, pitch 1, yaw 2) reachable at the neutral position, +-."""
    from .kinematics import reachable_batch
    from .spatial import rpy_to_matrix_batch

    angles = np.arange(0.0, math.pi / 2, step)
    out = []
    for sign in (1.0, -1.0):
        rpy = np.zeros((len(angles), 3))
        rpy[:, axis] = sign * angles
        R = rpy_to_matrix_batch(rpy) @ platform.neutral_rotation
        ok = reachable_batch(platform, np.broadcast_to(platform.neutral_position, (len(angles), 3)), R)
        out.append(angles[np.argmin(ok)] - step if not ok.all() else angles[-1])
    return float(min(out))


def workspace_report(out_dir) -> dict:
    """Write ``workspace_<platform>.png`` and ``workspace.json``; return the figures of merit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for name in ("slide", "rotary"):
        P = load_platform(name)
        y = np.linspace(-0.6, 0.6, 49)
        z = np.linspace(-0.45, 0.45, 37)
        exact = workspace_map(P, y, z, plane="yz")
        half = 0.5 * (exact[..., 1] - exact[..., 0])
        approx = np.array([[eq5_interval(P, [0, yy, zz, 0, 0, 0])[1] for yy in y] for zz in z])
        scale = largest_box_scale(P)
        summary[name] = {
            "axis": P.aux.hexapod_coordinate,
            "paper_box_reachable": box_reachable(P, PLAT_MAX),
            "largest_box_scale_of_paper_box": scale,
            "largest_box_half_extents_m": [scale * v for v in PLAT_MAX],
            "neutral_interval": [float(exact[len(z) // 2, len(y) // 2, 0]),
                                 float(exact[len(z) // 2, len(y) // 2, 1])],
            "tilt_reach_deg": {k: math.degrees(_tilt_reach(P, i)) for i, k in enumerate(("roll", "pitch", "yaw"))},
        }
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
        unit = "m" if P.aux.kind == "prismatic" else "rad"
        for ax, data, title in ((axes[0], half, "exact (closed form)"), (axes[1], approx, "Eq. 5 approximation")):
            im = ax.contourf(y, z, data, levels=20, cmap="viridis")
            ax.set_title(f"{name}: half-width of the {P.aux.hexapod_coordinate} interval, {title}")
            ax.set_xlabel("y offset [m]")
            ax.set_ylabel("z offset [m]")
            ax.add_patch(plt.Rectangle((-PLAT_MAX[1], -PLAT_MAX[2]), 2 * PLAT_MAX[1], 2 * PLAT_MAX[2],
                                       fill=False, ec="w", ls="--", lw=1.2))
            fig.colorbar(im, ax=ax, label=f"[{unit}]")
        fig.savefig(out / f"workspace_{name}.png", dpi=110)
        plt.close(fig)
    (out / "workspace.json").write_text(json.dumps(summary, indent=2))
    for name, s in summary.items():
        print(f"{name}: paper box reachable: {s['paper_box_reachable']}; largest box "
              f"+-[{', '.join(f'{v:.3f}' for v in s['largest_box_half_extents_m'])}] m; "
              f"neutral {s['axis']} interval [{s['neutral_interval'][0]:.3f}, {s['neutral_interval'][1]:.3f}]; "
              f"tilt reach (deg) {', '.join(f'{k} {v:.1f}' for k, v in s['tilt_reach_deg'].items())}")
    print(f"report written to {out}/")
    return summary
