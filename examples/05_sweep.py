"""A gain sweep on a local Dask cluster: the workspace strategy's Kp over two speed margins, each
point one task, the results a Parquet table; a second run finds every point already done.

    python examples/05_sweep.py

(A script that starts a local cluster runs it under ``if __name__ == "__main__":``: the worker
processes import the script again.)
"""

import pyarrow.parquet as pq

from rss_pin.sweep import run_sweep

SWEEP = {"job": "compare", "base": {"scenario": "impulse", "duration": 1.0},
         "grid": {"params.kp": {"logspace": [2.5, 3.5, 3]}, "speed_margin": [0.5, 0.98]}}


def main():
    stats = run_sweep(SWEEP, "gains.parquet", workers=2)
    print(f"{stats['points']} points, {stats['computed']} computed on 2 workers")
    for row in pq.read_table("gains.parquet").to_pylist():
        print(f"kp {row['params.kp']:7.1f}, speed margin {row['speed_margin']:.2f}: closest leg to its stroke end "
              f"{row['min_leg_margin'] * 1000:.1f} mm")
    again = run_sweep(SWEEP, "gains.parquet", workers=2)
    print(f"again: {again['computed']} computed, {again['found']} found already done")


if __name__ == "__main__":
    main()
