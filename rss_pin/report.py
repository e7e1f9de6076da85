"""The reports of ``make demo``: workspace, zero-g and docking, figures and figures of merit, written to a folder."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .platform.model import load_platform
from .platform.workspace import PLAT_MAX, box_reachable, largest_box_scale, spherical_interval, workspace_map


def _tilt_reach(platform, axis: int, step: float = math.radians(0.25)) -> float:
    """Largest angle about one axis (roll 0, pitch 1, yaw 2) reachable at the neutral position, +-."""
    from .platform.kinematics import reachable_batch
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
    """Write ``workspace_<platform>.png`` and ``workspace.json``.

    Args:
        out_dir: The folder.

    Returns:
        The figures of merit.
    """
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
        approx = np.array([[spherical_interval(P, [0, yy, zz, 0, 0, 0])[1] for yy in y] for zz in z])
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
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True, sharey=True)
        unit = "m" if P.aux.kind == "prismatic" else "rad"
        # one colour scale for both panels, so that a colour means the same half-width in each
        both = np.concatenate([half[np.isfinite(half)], approx[np.isfinite(approx)]])
        levels = np.linspace(float(both.min()), float(both.max()), 21)
        for ax, data, title in ((axes[0], half, "exact (closed form)"), (axes[1], approx, "Eq. 5 approximation")):
            im = ax.contourf(y, z, data, levels=levels, cmap="viridis")
            ax.set_title(title)
            ax.set_xlabel("y offset [m]")
            ax.add_patch(plt.Rectangle((-PLAT_MAX[1], -PLAT_MAX[2]), 2 * PLAT_MAX[1], 2 * PLAT_MAX[2],
                                       fill=False, ec="w", ls="--", lw=1.2))
        axes[0].set_ylabel("z offset [m]")
        fig.suptitle(f"{name}: half-width of the {P.aux.hexapod_coordinate} interval (dashed: the paper's box)")
        fig.colorbar(im, ax=axes, label=f"half-width [{unit}]")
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


def zero_g_report(out_dir, seed: int = 0) -> dict:
    """Identification and compensation on synthetic logs (Section III-C, Fig. 11).

    Args:
        out_dir: The folder: ``zero_g.png`` (the uncompensated against the compensated external
            wrench) and ``zero_g.json``.
        seed: The synthetic logs' seed.

    Returns:
        The figures.
    """
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .zerog.identification import IdentifiabilityWarning, identify_log
    from .zerog.payload import compensate_log
    from .zerog.synthetic import dynamic_program, make_log, paper_program, ur20_payload

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    P = load_platform("slide")
    truth = ur20_payload(P)
    rows = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        for prog in (paper_program(P), dynamic_program(P)):
            log = make_log(P, truth, prog, seed=seed)
            for method in ("sequential", "joint", "consistent"):
                r = identify_log(log, P.sensor_placement, method)
                b = log.truth["bias"]
                rows[f"{prog.name}/{method}"] = {
                    "mass": r.payload.mass, "com_error_mm": 1e3 * float(np.abs(r.payload.com - truth.com).max()),
                    "inertia_error": float(np.linalg.norm(r.payload.inertia - truth.inertia)
                                           / np.linalg.norm(truth.inertia)),
                    "force_bias_error": float(np.abs(r.force_bias - b[:3]).max()),
                    "torque_bias_error": float(np.abs(r.torque_bias - b[3:]).max()),
                    "unidentifiable": r.diagnostics["unidentifiable"]}
        ident = identify_log(make_log(P, truth, dynamic_program(P), seed=seed + 1), P.sensor_placement, "consistent")
    run = make_log(P, truth, dynamic_program(P, duration=40.0), pushes=8, seed=seed + 2)
    F = compensate_log(run, ident.payload, P.sensor_placement, ident.force_bias, ident.torque_bias)
    Ft = run.truth["F_ext"]
    n0 = 41
    rmse = {k: [float(np.sqrt(((X - Ft)[n0:, s] ** 2).sum(axis=1).mean())) for s in (slice(0, 3), slice(3, 6))]
            for k, X in (("uncompensated", run.wrench), ("compensated", F))}
    summary = {"truth_mass": truth.mass, "identification": rows,
               "external_wrench_rmse": {"uncompensated_N_Nm": rmse["uncompensated"],
                                        "compensated_N_Nm": rmse["compensated"],
                                        "paper_uncompensated_N_Nm": [282.0, 59.0],
                                        "paper_compensated_N_Nm": [16.0, 4.0]}}
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True, constrained_layout=True)
    for ax, X, title in ((axes[0], run.wrench, "uncompensated (F_ext taken as F_S)"),
                         (axes[1], F, "compensated (causal, identified payload)")):
        for k, c in enumerate("xyz"):
            ax.plot(run.t, X[:, k], lw=0.8, label=f"f{c}")
        ax.plot(run.t, Ft[:, :3], "k:", lw=0.8)
        ax.set_title(title)
        ax.set_ylabel("force [N]")
        ax.legend(fontsize=8, ncol=3)
    axes[1].set_xlabel("t [s]  (dotted: the true pushes)")
    fig.savefig(out / "zero_g.png", dpi=100)
    plt.close(fig)
    (out / "zero_g.json").write_text(json.dumps(summary, indent=2))
    c = rows["dynamic/consistent"]
    print(f"zero-g: dynamic/consistent mass {c['mass']:.3f} kg (truth 79.5), com error {c['com_error_mm']:.3f} mm, "
          f"inertia error {100 * c['inertia_error']:.2f} %; external wrench RMSE "
          f"{rmse['uncompensated'][0]:.0f} N / {rmse['uncompensated'][1]:.0f} N m -> "
          f"{rmse['compensated'][0]:.2f} N / {rmse['compensated'][1]:.2f} N m (paper: 282/59 -> 16/4)")
    return summary


def docking_report(out_dir) -> dict:
    """Write ``docking.png``, ``docking.json`` and ``docking.md``.

    The figure shows a default docking (approach, contact force, energy) and the restitution over
    delay for every compensation method against the ideal.

    Args:
        out_dir: The folder.

    Returns:
        The figures.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .simulator.config import METHODS
    from .simulator.loop import dock
    from .simulator.study import CONTACTS, restitution_table

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = dock()
    rows = restitution_table()
    t = log.column("t")
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    ax[0, 0].plot(t, -1e3 * log.column("penetration"))
    ax[0, 0].set(xlabel="t [s]", ylabel="gap, probe to face [mm]", title="approach and rebound (the lab's poses)")
    ax[0, 1].plot(t, log.column("chaser_vx"), label="chaser")
    ax[0, 1].plot(t, log.column("target_vx"), label="target")
    ax[0, 1].set(xlabel="t [s]", ylabel="lab x velocity [m/s]", title="the simulated spacecraft")
    ax[0, 1].legend()
    c = log.column("contact_force") > 0
    win = slice(max(0, c.argmax() - 15), len(c) - c[::-1].argmax() + 15)
    ax[0, 2].plot(t[win], log.column("contact_force")[win], label="in the lab (true)")
    ax[0, 2].plot(t[win], log.column("applied_contact")[win], "--", label="received by the spacecraft")
    ax[0, 2].set(xlabel="t [s]", ylabel="normal force [N]",
                 title=f"contact, delay {log.config['delay'] * 1e3:.0f} ms: the model feels it on time")
    ax[0, 2].legend()
    ax[1, 0].plot(t, log.column("energy"))
    ax[1, 0].set(xlabel="t [s]", ylabel="kinetic energy [J]", title="energy of the two spacecraft")
    for a, k in zip(ax[1, 1:], CONTACTS, strict=True):
        for m in METHODS:
            pts = [(r["delay"] * 1e3, r["restitution"]) for r in rows if r["method"] == m and r["stiffness"] == k]
            a.plot(*zip(*pts, strict=True), marker="o", label=m)
        ideal = next(r["restitution_ideal"] for r in rows if r["stiffness"] == k)
        a.axhline(ideal, color="k", lw=1.0, label="ideal (continuous)")
        a.set(xlabel="delay [ms]", ylabel="restitution",
              title=f"k = {k:.0e} N/m, c = {CONTACTS[k]:.0f} N s/m, 250 Hz")
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "docking.png", dpi=110)
    plt.close(fig)
    summary = {"default_run": log.summary, "restitution": rows}
    (out / "docking.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    lines = ["# Docking: restitution through the sampled, delayed loop (250 Hz)", "",
             "| stiffness [N/m] | delay [ms] | method | e | e ideal | e - ideal |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['stiffness']:.0e} | {r['delay'] * 1e3:.0f} | {r['method']} | {r['restitution']:.4f} | "
                     f"{r['restitution_ideal']:.4f} | {r['error']:+.4f} |")
    (out / "docking.md").write_text("\n".join(lines) + "\n")
    return summary
