"""A docking run's log and the figures measured on it.

:data:`COLUMNS` names the log's columns, one row a tick. :func:`summarise` measures the run on its
log: restitution, momentum and energy across the contact, the impulse received while the simulated
bodies were apart, whether the run stayed physics, and each platform's leg loads.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import save_log
from ..platform.loads import peak
from ..units import DOCK, with_units
from ..zerog.estimation import quat_to_matrix_batch
from .contact import PairGeometry
from .lab import SIDES, Lab

COLUMNS = (["t"] + [f"{s}_{c}" for s in SIDES for c in ("x", "y", "z", "vx", "vy", "vz")]
           + ["contact_force", "penetration", "chaser_fx", "target_fx", "applied_contact", "energy"]
           + ["slide_aux"] + [f"slide_l{i}" for i in range(1, 7)]
           + ["rotary_aux"] + [f"rotary_l{i}" for i in range(1, 7)]
           + ["saturated", "est_stiffness", "est_damping", "dropped"]
           + [f"{s}_{c}" for s in SIDES for c in ("qw", "qx", "qy", "qz", "wx", "wy", "wz")]
           + [f"{s}_cmd_{c}" for s in SIDES for c in ("fx", "fy", "fz", "tx", "ty", "tz")]
           + [f"{p}_f{i}" for p in ("slide", "rotary") for i in range(1, 7)]
           + [f"{s}_thrust_fx" for s in SIDES])
COL = {c: i for i, c in enumerate(COLUMNS)}
ACTIVE_FORCE = 1.0  # N: what the spacecraft receive above this counts as contact in the summary
CONTACT_GAP_TICKS = 5  # ticks: contact rows closer than this are one contact
APART = 5e-4  # m: simulated bodies farther apart than this are not in contact (the summary's impulse_apart)


@dataclass
class DockLog:
    """A docking run: ``data`` (ticks x len(COLUMNS)), its summary and configuration."""

    data: np.ndarray
    config: dict
    summary: dict = field(default_factory=dict)
    calibration: dict = field(default_factory=dict)
    tick_times: np.ndarray = field(default_factory=lambda: np.zeros(0))  # wall time of each tick [s]

    def column(self, name: str) -> np.ndarray:
        """One column of the log by name.

        Args:
            name: A name of :data:`COLUMNS`.

        Returns:
            The column, one value a tick.

        Raises:
            ValueError: No column has that name.
        """
        return self.data[:, COLUMNS.index(name)]

    def to_pandas(self):
        """The log as a table.

        Returns:
            A ``pandas.DataFrame`` of :data:`COLUMNS`, a row a tick.
        """
        import pandas as pd

        return pd.DataFrame(self.data, columns=list(COLUMNS))

    def save(self, path) -> Path:
        """Save the log: CSV, or Parquet when the suffix is ``.parquet`` (the summary in its metadata).

        Args:
            path: The file.

        Returns:
            The path written.

        Raises:
            OutputFileError: The file cannot be written.
        """
        return save_log(path, COLUMNS, self.data, {"kind": "dock", "config": self.config, "summary": self.summary})


def simulated_penetration(log: DockLog, geo: PairGeometry) -> np.ndarray:
    """The simulated spacecraft's penetration at each tick, from the log's centres and attitudes.

    Args:
        log: The run's log.
        geo: The contact geometry (:func:`~rss_pin.simulator.contact.pair_geometry`).

    Returns:
        One penetration a tick [m]; negative: apart.
    """
    rows = {s: (np.column_stack([log.column(f"{s}_{c}") for c in "xyz"]),
                quat_to_matrix_batch(np.column_stack([log.column(f"{s}_q{c}") for c in "wxyz"]))) for s in SIDES}
    (cc, Rc), (ct, Rt) = rows["chaser"], rows["target"]
    tip = cc + Rc @ geo.tip
    face = ct + Rt @ geo.face
    n = Rt @ geo.normal
    return np.einsum("ij,ij->i", face - tip, n)


def _in_contact(cols: dict) -> np.ndarray:
    """The rows in contact: the lab's, or what the spacecraft received above the sensors' noise."""
    return (cols["contact_force"] > 0) | (np.abs(cols["applied_contact"]) > ACTIVE_FORCE)


def contact_start(log: DockLog, geo: PairGeometry, thrust: dict | None = None, margin: int = 2) -> dict | None:
    """Both spacecraft as they were just before their first contact, for an ideal that starts there.

    The row is ``margin`` ticks before the first in which the lab's contact, the force the
    spacecraft received or the simulated bodies' own penetration says they touch (the summary's
    window): whatever a controller did before, the ideal then starts from the motion the run
    really had, under the wrenches the run then applied, tick by tick.

    Args:
        log: The run's log.
        geo: The contact geometry (:func:`~rss_pin.simulator.contact.pair_geometry`).
        thrust: Each side's constant wrench (the configuration's ``wrench``), added to the
            controller's of that row (``None``: none).
        margin: Ticks before the first contact.

    Returns:
        ``None`` when they never touch; else ``{"t", "margin", "chaser", "target"}``, each side
        ``{"position", "rotation", "twist", "wrench"}``: the centre of mass, the attitude (3, 3),
        ``[v; w]``, and ``(n, 6)`` the wrench it received besides the contact from that row on
        (the controller's and ``thrust``), all in {L}.
    """
    cols = {c: log.data[:, k] for k, c in enumerate(COLUMNS)}
    # (a row without the bodies' attitudes -- a lab run's first, the tare's last tick -- has no pose)
    posed = np.ones(len(log.data), bool)
    for side in SIDES:
        q = np.column_stack([cols[f"{side}_q{c}"] for c in "wxyz"])
        posed &= np.abs(np.einsum("ij,ij->i", q, q) - 1.0) < 1e-6
    touch = _in_contact(cols) | (posed & (simulated_penetration(log, geo) >= 0.0))
    idx = np.flatnonzero(touch)
    if not idx.size:
        return None
    i = max(0, int(idx[0]) - margin)
    row = log.data[i]
    out = {"t": float(row[COL["t"]]), "margin": margin}
    for side in SIDES:
        def vec(names, side=side):
            return np.array([row[COL[f"{side}_{k}"]] for k in names])

        w = log.data[i:, COL[f"{side}_cmd_fx"]:COL[f"{side}_cmd_fx"] + 6].copy()
        if thrust is not None:
            w += np.asarray(thrust[side], float)
        R = quat_to_matrix_batch(vec(["qw", "qx", "qy", "qz"])[None])[0]
        out[side] = {"position": vec(["x", "y", "z"]), "rotation": R,
                     "twist": np.concatenate([vec(["vx", "vy", "vz"]), vec(["wx", "wy", "wz"])]), "wrench": w}
    return out


def _closing_rate(chaser, target, lever_chaser, lever_target, normal) -> float:
    """The rate at which the chaser's point at ``lever_chaser`` closes on the target's at
    ``lever_target`` along ``normal`` (the direction the chaser pushes the target), for the twists
    ``[v; w]`` in {L}."""
    a, b = np.asarray(chaser, float), np.asarray(target, float)
    va = a[:3] + np.cross(a[3:], lever_chaser)
    vb = b[:3] + np.cross(b[3:], lever_target)
    return float((va - vb) @ np.asarray(normal, float))


def _contact_motion(log: DockLog, geo: PairGeometry, i: int) -> dict:
    """At log row ``i``: each spacecraft's twist ``[v; w]`` in {L}, the probe's tip minus each
    centre of mass and the direction the chaser pushes the target (minus the face's outward
    normal), in {L}."""
    row = log.data[i]
    state = {}
    for s in SIDES:
        c = np.array([row[COL[f"{s}_{k}"]] for k in "xyz"])
        v = np.array([row[COL[f"{s}_v{k}"]] for k in "xyz"])
        w = np.array([row[COL[f"{s}_w{k}"]] for k in "xyz"])
        R = quat_to_matrix_batch(np.array([[row[COL[f"{s}_q{k}"]] for k in "wxyz"]]))[0]
        state[s] = (c, v, w, R)
    (cc, vc, wc, Rc), (ct, vt, wt, Rt) = state["chaser"], state["target"]
    x = cc + Rc @ geo.tip
    n = Rt @ geo.normal
    return {"chaser": np.concatenate([vc, wc]).tolist(), "target": np.concatenate([vt, wt]).tolist(),
            "lever_chaser": (x - cc).tolist(), "lever_target": (x - ct).tolist(), "normal": (-n).tolist()}


def summarise(log: DockLog, m_c: float, m_t: float, config: dict, identification=None, geo=None,
              lab: Lab | None = None) -> dict:
    """Measure a run on its log.

    The restitution ``e = -dv_after/dv_before`` is the relative x velocity's across the first contact
    (the ticks in which the lab's contact or the force the spacecraft received is non-zero, with two
    ticks of margin either side; a later contact is another impact, counted in ``contacts``).
    Momentum and energy come before and after it; the contact's duration and peak force are the
    lab's true contact's.

    Args:
        log: The run's log.
        m_c: The chaser's mass [kg].
        m_t: The target's mass [kg].
        config: The run's checked configuration.
        identification: The identification's figures, added as they are.
        geo: The contact geometry: adds the normal rate's restitution, the levers, the normal, the
            twists after and the impulse received while the bodies were apart.
        lab: The layout: adds each platform's largest leg force and any overload.

    Returns:
        The summary, with its ``units``; ``valid`` is false, with the reason, when a platform could
        not follow its spacecraft; ``contact`` is ``none`` (they never touched), ``parted`` or
        ``ongoing`` (the first contact lasted to the end: no restitution), ``contacts`` how many.
    """
    cols = {c: log.data[:, k] for k, c in enumerate(COLUMNS)}
    dt = 1.0 / config["rate"]
    active = _in_contact(cols)
    out = {"restitution": None, "momentum_before": None, "momentum_after": None, "energy_before": None,
           "energy_after": None}
    idx = np.flatnonzero(active)
    # the first contact is measured: its rows, with gaps shorter than CONTACT_GAP_TICKS closed (a
    # force that flickers about the threshold as it starts or ends); a later one is another impact
    breaks = np.flatnonzero(np.diff(idx) > CONTACT_GAP_TICKS)
    first_end = int(idx[breaks[0]]) if breaks.size else (int(idx[-1]) if idx.size else -1)
    # whether there is a contact to measure: none, one that ended, one that lasted to the end
    out["contact"] = "none" if not idx.size else ("ongoing" if first_end + 3 >= len(active) else "parted")
    out["contacts"] = 0 if not idx.size else int(breaks.size) + 1
    vrel = cols["chaser_vx"] - cols["target_vx"]
    p = m_c * cols["chaser_vx"] + m_t * cols["target_vx"]
    if idx.size:
        # two ticks of margin either side: the motion there is free, so the figures do not depend on it
        i0, i1 = max(0, int(idx[0]) - 2), first_end + 3
        if i1 < len(vrel):
            out.update(restitution=float(-vrel[i1] / vrel[i0]) if vrel[i0] != 0 else None,
                       momentum_before=float(p[i0]), momentum_after=float(p[i1]),
                       energy_before=float(cols["energy"][i0]), energy_after=float(cols["energy"][i1]))
    if geo is not None and idx.size and i1 < len(vrel):
        # the normal rate at the contact point (the tip) before and after, the levers at first touch
        before, after = _contact_motion(log, geo, i0), _contact_motion(log, geo, i1)
        touch = _contact_motion(log, geo, int(idx[0]))
        levers = (touch["lever_chaser"], touch["lever_target"], touch["normal"])
        rate0 = _closing_rate(before["chaser"], before["target"], *levers)
        rate1 = _closing_rate(after["chaser"], after["target"], *levers)
        out.update(restitution_normal=float(-rate1 / rate0) if rate0 != 0 else None,
                   lever_chaser=touch["lever_chaser"], lever_target=touch["lever_target"], normal=touch["normal"],
                   after={"chaser": after["chaser"], "target": after["target"]})
    if geo is not None:
        # the impulse the spacecraft received while the simulated bodies were apart by more than
        # APART: a contact that did not happen in the simulation, only in the lab. What is not the
        # sensors' (the thrust, the controller's, an operator's, a lab run's launch) is left out.
        f = np.abs(cols["chaser_fx"] - cols["chaser_thrust_fx"])
        total = float(f.sum() * dt)
        apart = simulated_penetration(log, geo) < -APART
        out["impulse_apart"] = float(f[apart].sum() * dt / total) if total > 0 else 0.0
    sat = np.flatnonzero(cols["saturated"] > 0)
    # a platform that cannot follow makes its spacecraft do what it did: the run is then no physics
    out["valid"] = not sat.size
    out["invalid_reason"] = None if not sat.size else (
        f"a platform could not follow its spacecraft on {sat.size} ticks from t = {cols['t'][sat[0]]:.3f} s: "
        "each was made to do what its platform did")
    # the contact the spacecraft received; the peak the lab's truth, where the log has it (a lab
    # run's does not: its figure has no value)
    truth = cols["contact_force"][np.isfinite(cols["contact_force"])]
    out.update(contact_duration=float((np.abs(cols["applied_contact"]) > ACTIVE_FORCE).sum() * dt),
               peak_force=float(truth.max()) if truth.size else None,
               saturated_ticks=int(cols["saturated"].sum()), dropped_samples=int(cols["dropped"].sum()),
               compensation=config["compensation"], delay=config["delay"], rate=config["rate"],
               stiffness=config["contact"]["stiffness"], damping=config["contact"]["damping"])
    if lab is not None:
        out.update(leg_loads(cols, lab))
    if identification:
        out["identification"] = identification
    return with_units(out, DOCK)


def leg_loads(cols: dict, lab: Lab) -> dict:
    """Each platform's largest leg force of a log, and the first leg past its effort.

    Args:
        cols: The log's columns by name.
        lab: The layout (each platform's ``leg_effort``).

    Returns:
        ``{"leg_force_peak": {platform: N}, "leg_overload": None or which leg, when, how much}``.
    """
    peaks, first = {}, None
    for side in (lab.chaser, lab.target):
        P = side.platform
        f = np.column_stack([cols[f"{P.name}_f{i}"] for i in range(1, 7)])
        top, tick, leg = peak(f, P.leg_effort)
        peaks[P.name] = top
        if tick >= 0 and (first is None or cols["t"][tick] < first[0]):
            first = (float(cols["t"][tick]), P.name, leg, float(f[tick, leg]), float(P.leg_effort[leg]))
    over = None if first is None else (
        f"{first[1]} leg {first[2] + 1} carried {first[3]:.0f} N at t = {first[0]:.3f} s, beyond its "
        f"effort of {first[4]:.0f} N")
    return {"leg_force_peak": peaks, "leg_overload": over}


__all__ = ["COL", "COLUMNS", "DockLog", "leg_loads", "simulated_penetration", "summarise"]
