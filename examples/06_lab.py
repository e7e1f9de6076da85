"""Drive the emulated lab over the network: the emulator in a process of its own (the sensors'
RDT streams and the drive endpoints on 127.0.0.1), the lab runtime in this one -- the same loop
that drives a real lab -- for a docking of 4.5 s, then the log read back.

    python examples/06_lab.py

From the shell, the same is `rss-pin lab config > lab.yaml`, `rss-pin lab emulate lab.yaml` and
`rss-pin lab run lab.yaml --log run.parquet --duration 4.5` (the README's "The real lab").
"""

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from rss_pin.hardware import lab_config, read_run_log
from rss_pin.hardware.config import defaults
from rss_pin.hardware.runtime import LabRuntime
from rss_pin.simulator.loop import Docking

if __name__ == "__main__":
    tmp = Path(tempfile.mkdtemp())
    c = defaults()  # every key at its default: the emulated lab on 127.0.0.1, its default ports
    # the emulated chaser starts where the docking starts (else the runtime first moves it there)
    start = Docking({**c["docking"], "rate": c["rate"]}, prepare=False).prepare_aux["chaser"]
    c["emulator"]["start_aux"]["slide"] = float(start)
    c["watchdog_ticks"] = 10  # 40 ms: a shared machine stalls a process for tens of ms now and then
    path = tmp / "lab.yaml"
    path.write_text(yaml.safe_dump(c, sort_keys=False))
    emulator = subprocess.Popen([sys.executable, "-m", "rss_pin.cli", "lab", "emulate", str(path)],
                                stdout=subprocess.PIPE, text=True)
    try:
        print(emulator.stdout.readline().strip())
        summary = LabRuntime(lab_config(path), tmp / "run.parquet", duration=4.5).run()
    finally:
        emulator.terminate()
        emulator.wait(10)
    cols, meta, events, _ = read_run_log(tmp / "run.parquet")
    run = cols["mode"] == 2
    vc, vt = cols["chaser_vx"][run], cols["target_vx"][run]
    t = cols["t"][run]
    # the contact: what the spacecraft received along the face normal, after their 1 s launch
    if not run.any():  # a watchdog held the platforms before the run began (the holds below say why)
        print("0 ticks of the run: held before it began")
    elif len(touched := np.flatnonzero((np.abs(cols["applied_contact"][run]) > 1.0) & (t > t[0] + 1.2))):
        k = touched[0]
        print(f"{int(run.sum())} ticks at {meta['rate']:g} Hz; contact from {t[k] - t[0]:.2f} s; "
              f"chaser {vc[k - 5]:.4f} -> {vc[-1]:.4f} m/s, target {vt[k - 5]:.4f} -> {vt[-1]:.4f} m/s")
    else:
        print(f"{int(run.sum())} ticks at {meta['rate']:g} Hz; no contact")
    faults = [h["reason"] for h in summary["holds"] if not h["reason"].startswith("stop")]
    print("holds: " + (", ".join(faults) or "none"))
