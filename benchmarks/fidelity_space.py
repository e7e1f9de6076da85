"""The default compensation over the space of labs it must hold in, drawn at random.

Each law of issue 26's space (linear, Hunt-Crossley, the power law with n = 1 and n = 2), at a soft
and a stiff contact, meets random labs: a transport delay and a first-order servo lag each in
0-10 ms, and a second-order servo of 10, 20 or 40 Hz or none. A last set adds the sensors' noise
and an identified payload. Every docking is 1.2 s of a central impact, and its restitution is set
beside the continuous ideal's. The loop is told none of the lab.

    python benchmarks/fidelity_space.py --seed 7 --workers 2

prints one line a lab and exits 1 if any passes its bound: 0.02 of the ideal, 0.05 with noise.
"""

from __future__ import annotations

import argparse
import sys
from multiprocessing import Pool

import numpy as np

SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}
# (law, stiffness [N/m^n], damping, exponent): a soft and a stiff contact of each law
LAWS = [("linear", 1e5, 600.0, None), ("linear", 1e7, 6000.0, None), ("hunt-crossley", 1e6, 1e6, None),
        ("hunt-crossley", 1e7, 3e7, None), ("power", 1e6, 3000.0, 1.0), ("power", 1e7, 1e7, 2.0)]
BANDWIDTHS = (None, 10.0, 20.0, 40.0)
BOUND, NOISY_BOUND = 0.02, 0.05


def labs(seed: int, per_law: int) -> list[dict]:
    """The labs to run: ``per_law`` noise-free ones a contact, and one with noise for four of them.

    Args:
        seed: The random generator's seed.
        per_law: How many noise-free labs each contact meets.

    Returns:
        One mapping a lab: the contact, the delay, the lag, the bandwidth and whether it is noisy.
    """
    rng = np.random.default_rng(seed)
    out = []
    for k, (law, stiffness, damping, exponent) in enumerate(LAWS):
        for noisy in [False] * per_law + ([True] if k < 4 else []):
            out.append({"law": law, "stiffness": stiffness, "damping": damping, "exponent": exponent,
                        "delay": float(rng.uniform(0.0, 0.01)), "lag": float(rng.uniform(0.0, 0.01)),
                        "bandwidth": None if noisy else BANDWIDTHS[int(rng.integers(len(BANDWIDTHS)))],
                        "noisy": noisy})
    return out


def run(lab: dict) -> dict:
    """Dock in one lab.

    Args:
        lab: One of :func:`labs`'.

    Returns:
        The lab with ``e``, ``e_ideal``, ``error`` and ``impulse_apart`` added.
    """
    from rss_pin.simulator.loop import Docking

    contact = {**SHORT["contact"], "law": lab["law"], "stiffness": lab["stiffness"], "damping": lab["damping"]}
    if lab["exponent"] is not None:
        contact["exponent"] = lab["exponent"]
    config = {**SHORT, "contact": contact, "delay": lab["delay"], "servo_lag": lab["lag"],
              "servo_bandwidth": lab["bandwidth"]}
    if lab["noisy"]:
        config.update(noise=True, payload="identified")
    d = Docking(config)
    s = d.run().summary
    ideal = d.ideal_restitution()
    error = None if s["restitution"] is None or ideal is None else s["restitution"] - ideal
    return {**lab, "e": s["restitution"], "e_ideal": ideal, "error": error, "impulse_apart": s["impulse_apart"]}


def main(argv=None) -> int:
    """Run the labs and print each one's error.

    Args:
        argv: The arguments (default: ``sys.argv[1:]``).

    Returns:
        0 if every lab is within its bound, else 1.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="the labs' random seed (default 7)")
    ap.add_argument("--per-law", type=int, default=3, help="noise-free labs a contact (default 3)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = ap.parse_args(argv)
    worst = {False: 0.0, True: 0.0}
    failed = 0
    with Pool(args.workers) as pool:
        for r in pool.imap(run, labs(args.seed, args.per_law)):
            bound = NOISY_BOUND if r["noisy"] else BOUND
            bad = r["error"] is None or abs(r["error"]) > bound
            failed += bad
            if r["error"] is not None:
                worst[r["noisy"]] = max(worst[r["noisy"]], abs(r["error"]))
            servo = f"{r['bandwidth']:g} Hz" if r["bandwidth"] else "no 2nd order"
            lab = (f"{r['law']:13s} k {r['stiffness']:8.0e}  delay {r['delay'] * 1e3:4.1f} ms  "
                   f"lag {r['lag'] * 1e3:4.1f} ms  {servo:12s} {'noise' if r['noisy'] else '     '}")
            found = ("no contact, or no parting" if r["error"] is None else
                     f"e {r['e']:.4f} ideal {r['e_ideal']:.4f}  error {r['error']:+.4f}  "
                     f"apart {r['impulse_apart']:.4f}")
            print(f"{lab}  {found}{'  BEYOND ' + str(bound) if bad else ''}", flush=True)
    print(f"largest |e - e_ideal|: {worst[False]:.4f} noise-free (bound {BOUND}), {worst[True]:.4f} with noise "
          f"and an identified payload (bound {NOISY_BOUND}); {failed} beyond")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
