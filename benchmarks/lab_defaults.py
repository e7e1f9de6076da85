"""The README's `rss-pin lab emulate` + `rss-pin lab run` at their defaults, again and again, while
another process keeps one of the two cores busy: each run's restitution against its ideal, and
whether it kept its deadlines in contact (issue 34's figure).

    python benchmarks/lab_defaults.py --runs 10

Each run: a fresh emulator on the default ports, `lab run --duration 10` (the README's), the
summary's docking figures read from its `--json`. The busy process is a pure-Python loop.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BUSY = "while True: pass"


def one(folder: Path, k: int) -> dict:
    """One emulated lab and one lab run; its docking figures, exit code and holds."""
    cli = [sys.executable, "-m", "rss_pin.cli", "lab"]
    em = subprocess.Popen([*cli, "emulate", str(folder / "lab.yaml")], stdout=subprocess.PIPE, text=True)
    try:
        em.stdout.readline()  # ("emulating the lab: ..." once its sockets are bound)
        out = subprocess.run([*cli, "run", str(folder / "lab.yaml"), "--log", str(folder / f"run{k}.parquet"),
                              "--json", str(folder / f"run{k}.json"), "--duration", "10"],
                             capture_output=True, text=True, timeout=180)
    finally:
        em.terminate()
        em.wait(10)
    summary = json.loads((folder / f"run{k}.json").read_text()) if (folder / f"run{k}.json").exists() else {}
    dock = summary.get("docking") or {}
    return {"rc": out.returncode, "restitution": dock.get("restitution"), "ideal": dock.get("restitution_ideal"),
            "valid": dock.get("valid"), "holds": [h["reason"] for h in summary.get("holds", [])
                                                  if not h["reason"].startswith("stop")]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    args = ap.parse_args(argv)
    folder = Path(tempfile.mkdtemp())
    (folder / "lab.yaml").write_text(subprocess.run([sys.executable, "-m", "rss_pin.cli", "lab", "config"],
                                                    capture_output=True, text=True, check=True).stdout)
    busy = subprocess.Popen([sys.executable, "-c", BUSY])
    rows = []
    try:
        for k in range(args.runs):
            t0 = time.monotonic()
            rows.append(one(folder, k))
            r = rows[-1]
            err = None if r["restitution"] is None or r["ideal"] is None else r["restitution"] - r["ideal"]
            print(f"run {k + 1}: exit {r['rc']}, e {r['restitution']}, ideal {r['ideal']}, "
                  f"e - ideal {'-' if err is None else f'{err:+.4f}'}, "
                  f"{'figures void (a deadline missed in contact)' if r['valid'] is False else 'deadlines kept'}, "
                  f"holds {r['holds'] or 'none'} ({time.monotonic() - t0:.0f} s)", flush=True)
    finally:
        busy.kill()
    within = sum(1 for r in rows if r["rc"] == 0 and r["restitution"] is not None and r["ideal"] is not None
                 and abs(r["restitution"] - r["ideal"]) <= 0.02)
    void = sum(1 for r in rows if r["valid"] is False)
    print(f"{within} of {len(rows)} runs within 0.02 of the ideal; {void} said their figures are void")


if __name__ == "__main__":
    main()
