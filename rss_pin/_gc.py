"""The loops' hold on Python's cyclic garbage collector.

A collection runs when allocations pass a threshold, in whatever tick that happens: a full one
scans every object of the process (some 130 000 with Pinocchio and numba loaded: tens of ms). The
loops (the simulator's, the lab runtime's, the emulated lab's) make no reference cycles, so for
their run the collector is switched off, and what exists at its start is frozen out of every later
scan.
"""

from __future__ import annotations

import gc
from collections.abc import Callable


def hold_collections(collect: bool = False) -> Callable[[], None]:
    """Freeze what exists and disable the collector (``collect``: collect once first, some 0.1 s);
    returns the function that puts the collector back as it was. A freeze made before is left
    to whoever made it (nothing is frozen or unfrozen here then)."""
    enabled, theirs = gc.isenabled(), gc.get_freeze_count() > 0
    if collect:
        gc.collect()
    if not theirs:
        gc.freeze()
    gc.disable()

    def restore() -> None:
        if not theirs:
            gc.unfreeze()
        if enabled:
            gc.enable()

    return restore
