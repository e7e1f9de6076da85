"""The real lab: the simulator loop over the network, in real time, failing safe.

:mod:`.protocol` (the wire formats, byte by byte), :mod:`.config` (the lab configuration),
:mod:`.clients` (the runtime's ends of the streams), :mod:`.runtime` (``rss-pin lab run``),
:mod:`.runlog` (its log, written as it runs) and :mod:`.emulator` (``rss-pin lab emulate``: the
emulated lab on the same protocols, for trying and testing it on one machine).
"""

from .config import lab_config
from .runlog import read_run_log

__all__ = ["lab_config", "read_run_log"]
