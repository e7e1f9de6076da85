"""A docking in the emulated lab: two spacecraft, both platforms, a contact through a 4 ms delay.

    python examples/04_docking.py
"""

from rss_pin.simulator.loop import dock

for method in ("none", "model"):
    log = dock({"compensation": method, "delay": 0.004, "duration": 1.2, "contact": {"gap": 0.02}})
    s = log.summary
    print(f"{method:>6}: restitution {s['restitution']:.4f} for an ideal {s['restitution_ideal']:.4f}, "
          f"peak force {s['peak_force']:.0f} N")
