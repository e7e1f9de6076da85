"""The restitution study: every delay compensation method over delay and contact stiffness,
against the continuous ideal -- the table of ``make demo``'s docking report and notebook 03.

Each point is a short docking run (a 2 cm gap, 1.2 s: the contact is over by 0.7 s) in the emulated
lab; its figures are measured on the run's log (:func:`~rss_pin.simulator.summary.summarise`).
"""

from __future__ import annotations

import copy

from .config import METHODS
from .loop import dock

# the two contacts: stiffness [N/m] -> damping [N s/m]
CONTACTS = {1.0e5: 600.0, 1.0e6: 3000.0}
DELAYS = (0.0, 0.004, 0.008)
SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}


def restitution_table(methods=METHODS, delays=DELAYS, contacts=None, base=None, progress=None) -> list[dict]:
    """The restitution over every combination of method, delay and contact.

    Args:
        methods: The compensation methods.
        delays: The lab's delays [s].
        contacts: ``{name: {stiffness, damping}}`` (default: :data:`CONTACTS`).
        base: A configuration over :data:`SHORT`.
        progress: Called with 1 after each run.

    Returns:
        Rows ``{method, delay, stiffness, damping, restitution, restitution_ideal, error,
        momentum_error, peak_force}``.
    """
    contacts = CONTACTS if contacts is None else contacts
    rows = []
    for k, c in contacts.items():
        for delay in delays:
            for m in methods:
                cfg = copy.deepcopy(SHORT)
                cfg.update(copy.deepcopy(base or {}))
                cfg.update(compensation=m, delay=delay)
                cfg["contact"] = {**SHORT["contact"], **(base or {}).get("contact", {}), "stiffness": k, "damping": c}
                s = dock(cfg).summary
                e, e0 = s["restitution"], s["restitution_ideal"]
                rows.append({"method": m, "delay": delay, "stiffness": k, "damping": c, "restitution": e,
                             "restitution_ideal": e0, "error": None if e is None else e - e0,
                             "momentum_error": s["momentum_after"] / s["momentum_before"] - 1.0,
                             "peak_force": s["peak_force"]})
                if progress is not None:
                    progress(1)
    return rows
