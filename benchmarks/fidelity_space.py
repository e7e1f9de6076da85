"""The default compensation in labs it was never tuned on, drawn at random from issue 34's space.

Each lab draws a transport delay of 2-10 ms with a jitter of up to +-0.5 ms; the aux and each leg a
servo of its own (a lag of 0-5 ms, a second-order mode of 15-40 Hz with zeta 0.4-0.8, or both in
series); the sensors' filter (a first-order or Butterworth low-pass of 100-500 Hz, or the mean over
a loop period); and a contact law: linear, Hunt-Crossley, the power law or a stiffening spring
``k d (1 + (d/d0)^2) + c d'``. A share of the labs adds the sensors' and encoders' noise. Every
docking is a central impact of 1.2 s; the loop is told none of the lab: it measures the response
and the sensors' delay with its probe, and the law with its calibration touch.

    python benchmarks/fidelity_space.py --seed 7 --labs 24 --workers 2

prints one line a lab, then the table by family (the worst of each figure), and exits 1 if any
lab passes a bound: |e - e_ideal| 0.02 (0.05 with noise); 2 % of the impulse while the simulated
bodies were apart (noise-free); momentum within 0.5 %; the touch met the face at no more than
3 mm/s, once.
"""

from __future__ import annotations

import argparse
import sys
from multiprocessing import Pool

import numpy as np

SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}
# (law, stiffness [N/m^n], damping, extra): a soft and a stiff contact of each law
LAWS = [("linear", 1e5, 600.0, {}), ("linear", 1e7, 6000.0, {}),
        ("hunt-crossley", 1e6, 1e6, {}), ("hunt-crossley", 1e7, 3e7, {}),
        ("power", 1e7, 1e7, {"exponent": 2.0}),
        ("stiffening", 1e5, 600.0, {"depth": 1e-3}), ("stiffening", 1e6, 3000.0, {"depth": 3e-4})]
FILTERS = ("lowpass 1", "lowpass 2", "mean")
BOUND, NOISY_BOUND, APART_BOUND, MOMENTUM_BOUND, MEET_BOUND = 0.02, 0.05, 0.02, 0.005, 0.003


def _servo(rng) -> tuple:
    """One axis' servo: ``(lag [s], bandwidth [Hz] or None, zeta)``."""
    kind = int(rng.integers(3))  # 0: a lag, 1: a second-order mode, 2: both in series
    lag = float(rng.uniform(0.0, 0.005)) if kind != 1 else 0.0
    bw = float(rng.uniform(15.0, 40.0)) if kind != 0 else None
    return lag, bw, float(rng.uniform(0.4, 0.8))


FAMILIES = ("jitter", "filter", "noise")


def labs(seed: int, n: int, noisy_share: float = 0.25, without=()) -> list[dict]:
    """The labs to run, drawn at random.

    Args:
        seed: The random generator's seed.
        n: How many labs.
        noisy_share: The share of them with the sensors' and encoders' noise.
        without: Families of :data:`FAMILIES` to leave out of every lab (the same draws otherwise).

    Returns:
        One mapping a lab: ``law``, ``stiffness``, ``damping``, ``extra`` (the law's other
        parameters), ``delay``, ``jitter``, ``servos`` (``{side: seven (lag, bandwidth, zeta)}``),
        ``filter`` and ``noisy``.
    """
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        law, stiffness, damping, extra = LAWS[k % len(LAWS)]
        # (a first-order lag of the whole platform's drives, and each axis' own servo in series)
        servos = {s: [_servo(rng) for _ in range(7)] for s in ("chaser", "target")}
        kind = FILTERS[int(rng.integers(len(FILTERS)))]
        filt = "mean" if kind == "mean" else {"kind": "lowpass", "cutoff": float(rng.uniform(100.0, 500.0)),
                                             "order": int(kind[-1])}
        out.append({"law": law, "stiffness": stiffness, "damping": damping, "extra": extra,
                    "delay": float(rng.uniform(0.002, 0.010)), "jitter": float(rng.uniform(0.0, 0.0005)),
                    "servos": servos, "filter": filt, "noisy": bool(rng.uniform() < noisy_share)})
    for lab in out:
        if "jitter" in without:
            lab["jitter"] = 0.0
        if "filter" in without:
            lab["filter"] = None
        if "noise" in without:
            lab["noisy"] = False
    return out


def config(lab: dict) -> dict:
    """The docking configuration of a lab.

    Args:
        lab: One of :func:`labs`'.

    Returns:
        A configuration for :class:`~rss_pin.simulator.loop.Docking`.
    """
    contact = {**SHORT["contact"], "law": lab["law"], "stiffness": lab["stiffness"], "damping": lab["damping"],
               **lab["extra"]}

    def per_side(i):
        return {s: [ax[i] for ax in lab["servos"][s]] for s in ("chaser", "target")}

    return {**SHORT, "contact": contact, "delay": lab["delay"], "jitter": lab["jitter"],
            "servo_lag": per_side(0), "servo_bandwidth": per_side(1), "servo_damping_ratio": per_side(2),
            "sensor_filter": lab["filter"], "noise": lab["noisy"]}


def run(lab: dict) -> dict:
    """Dock in one lab.

    Args:
        lab: One of :func:`labs`'.

    Returns:
        The lab with ``e``, ``e_ideal``, ``error``, ``impulse_apart``, ``momentum`` (the relative
        change), ``meet`` (the touch's speed at the onset [m/s]), ``contacts`` (the touch's) and
        ``failure`` (why the preparation or the run stopped, or ``None``) added.
    """
    from rss_pin.errors import RssPinError
    from rss_pin.simulator.loop import Docking

    out = {**lab, "e": None, "e_ideal": None, "error": None, "impulse_apart": None, "momentum": None,
           "meet": None, "contacts": None, "failure": None}
    try:
        d = Docking(config(lab))
        s = d.run().summary
    except RssPinError as exc:
        out["failure"] = str(exc)
        return out
    cal = d.calibration
    ideal = d.ideal_restitution()
    out.update(e=s["restitution"], e_ideal=ideal, impulse_apart=s["impulse_apart"],
               meet=cal["truth"]["onset_speed"], contacts=cal["truth"]["contacts"])
    if s["restitution"] is not None and ideal is not None:
        out["error"] = s["restitution"] - ideal
    if s["momentum_before"]:
        out["momentum"] = abs(s["momentum_after"] / s["momentum_before"] - 1.0)
    return out


def problems(r: dict) -> list[str]:
    """The bounds a lab's docking passed.

    Args:
        r: One of :func:`run`'s.

    Returns:
        One phrase a bound passed (empty: none).
    """
    if r["failure"]:
        return [r["failure"]]
    out = []
    bound = NOISY_BOUND if r["noisy"] else BOUND
    if r["error"] is None or not abs(r["error"]) <= bound:
        out.append(f"|e - e_ideal| beyond {bound}")
    if not r["noisy"] and not (r["impulse_apart"] is not None and r["impulse_apart"] <= APART_BOUND):
        out.append(f"impulse apart beyond {APART_BOUND:.0%}")
    if r["momentum"] is None or not r["momentum"] <= MOMENTUM_BOUND:
        out.append(f"momentum beyond {MOMENTUM_BOUND:.1%}")
    if r["meet"] is None or not r["meet"] <= MEET_BOUND:
        out.append(f"the touch met the face beyond {MEET_BOUND * 1e3:g} mm/s")
    if r["contacts"] != 1:
        out.append(f"the touch met the face {r['contacts']} times")
    return out


def describe(r: dict) -> str:
    """A lab in a line.

    Args:
        r: One of :func:`labs`' (or :func:`run`'s).

    Returns:
        The law, the delay and jitter, the servos' kinds, the filter and the noise.
    """
    f = r["filter"]
    if f is None or f == "mean":
        filt = "none" if f is None else "mean"
    else:
        filt = f"{'LP' if f['order'] == 1 else 'BW'} {f['cutoff']:3.0f} Hz"
    kinds = "".join("LMB"[(lag > 0) + 2 * (bw is not None) - 1] for lag, bw, _ in r["servos"]["chaser"])
    return (f"{r['law']:13s} k {r['stiffness']:5.0e}  {r['delay'] * 1e3:4.1f}+-{r['jitter'] * 1e3:.2f} ms  "
            f"servos {kinds}  {filt:10s} {'noise' if r['noisy'] else '     '}")


def table(results: list[dict]) -> str:
    """The study's table, a row a law and noise: the labs and the worst of each figure.

    Args:
        results: :func:`run`'s.

    Returns:
        A Markdown table.
    """
    rows = ["| law | noise | labs | worst abs(e - e_ideal) | worst impulse apart | worst momentum | "
            "fastest touch [mm/s] | touches | within bounds |", "|---|---|---|---|---|---|---|---|---|"]

    def worst(xs, f="{:.4f}"):
        xs = [x for x in xs if x is not None]
        return f.format(max(xs)) if xs else "-"

    for law in dict.fromkeys(r["law"] for r in results):
        for noisy in (False, True):
            group = [r for r in results if r["law"] == law and r["noisy"] == noisy]
            if not group:
                continue
            rows.append(f"| {law} | {'yes' if noisy else 'no'} | {len(group)} | "
                        f"{worst([abs(r['error']) if r['error'] is not None else None for r in group])} | "
                        f"{worst([r['impulse_apart'] for r in group], '{:.2%}')} | "
                        f"{worst([r['momentum'] for r in group], '{:.3%}')} | "
                        f"{worst([None if r['meet'] is None else r['meet'] * 1e3 for r in group], '{:.2f}')} | "
                        f"{worst([r['contacts'] for r in group], '{:d}')} | "
                        f"{sum(not problems(r) for r in group)} of {len(group)} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    """Run the labs, print each one's figures and the table.

    Args:
        argv: The arguments (default: ``sys.argv[1:]``).

    Returns:
        0 if every lab is within its bounds, else 1.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="the labs' random seed (default 7)")
    ap.add_argument("--labs", type=int, default=28, help="how many labs (default 28: four a law)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--without", default="", help=f"families to leave out, comma-separated: {', '.join(FAMILIES)}")
    args = ap.parse_args(argv)
    without = [x for x in args.without.split(",") if x]
    if not set(without) <= set(FAMILIES):
        ap.error(f"--without: {', '.join(sorted(set(without) - set(FAMILIES)))} is none of {', '.join(FAMILIES)}")
    results = []
    with Pool(args.workers) as pool:
        for r in pool.imap(run, labs(args.seed, args.labs, without=without)):
            results.append(r)
            if r["failure"]:
                found = f"no run: {r['failure']}"
            elif r["error"] is None:
                found = "no contact, or no parting"
            else:
                found = (f"e {r['e']:.4f} ideal {r['e_ideal']:.4f} error {r['error']:+.4f}  apart "
                         f"{r['impulse_apart']:.4f}  touch {r['meet'] * 1e3:.2f} mm/s x{r['contacts']}")
            bad = problems(r)
            print(f"{describe(r)}  {found}{'  BEYOND: ' + '; '.join(bad) if bad else ''}", flush=True)
    print()
    print(table(results))
    failed = sum(bool(problems(r)) for r in results)
    print(f"\n{len(results) - failed} of {len(results)} labs within every bound")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
