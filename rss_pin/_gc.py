"""The loops' hold on Python's cyclic garbage collector.

A collection runs when allocations of container objects pass a threshold, in whatever tick that
happens: a full one scans every object of the process (some 56 000 with Pinocchio and a docking
loaded: milliseconds). The lab runtime's and the emulated lab's loops (their datagrams, dicts and
records each tick) make no reference cycles, so for their run the collector is switched off, and
what exists at its start is frozen out of every later scan. (A docking in the emulated lab,
``Docking.run``, runs no collection at all: ``gc.get_stats()`` counts none over a 6 s one.) Holds
may overlap (threads of one process): the collector is put back when the last one ends.
"""

from __future__ import annotations

import gc
import threading
from collections.abc import Callable

_lock = threading.Lock()
_holds = 0
_found = (True, False)  # when the first hold began: (collector enabled, a freeze made by someone else)


def hold_collections(collect: bool = False) -> Callable[[], None]:
    """Freeze what exists and disable the garbage collector until the hold ends.

    The collector is put back as the first hold found it when the last hold ends. A freeze made
    before is left to whoever made it (nothing is frozen or unfrozen here then).

    Args:
        collect: Collect once first (some 0.1 s).

    Returns:
        The function that ends this hold (once; calling it again does nothing).
    """
    global _holds, _found
    with _lock:
        if _holds == 0:
            _found = (gc.isenabled(), gc.get_freeze_count() > 0)
            if collect:
                gc.collect()
            if not _found[1]:
                gc.freeze()
            gc.disable()
        _holds += 1
    ended = False

    def restore() -> None:
        global _holds
        nonlocal ended
        with _lock:
            if ended:
                return
            ended = True
            _holds -= 1
            if _holds == 0:
                enabled, theirs = _found
                if not theirs:
                    gc.unfreeze()
                if enabled:
                    gc.enable()

    return restore
