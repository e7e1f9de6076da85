"""Your controller in the loop: an approach that brakes from 5 towards 1 cm/s, then coasts into contact.

The controller sees each spacecraft's state (position, attitude, twist, the sensed wrench) once a
tick and returns each one's thrust [f; tau] in {L}. It flies the same docking with and without the
contact compensation; only the compensation keeps the contact's energy.

    python examples/08_controller.py
"""

import numpy as np

from rss_pin.simulator.contact import restitution_1dof
from rss_pin.simulator.loop import Docking

TOUCH = 3.6  # m between the centres where the probe's tip meets the face (2.0 + 1.6, urdf/lab.yaml)


def braking_approach(t, chaser, target):
    """Close at up to 5 cm/s, braking to 1 cm/s as the gap shrinks; coast over the last 2 mm (the
    contact is then the spacecraft's alone) and from any sensed contact on."""
    gap = (target.position[0] - chaser.position[0]) - TOUCH
    braking_approach.coasting |= gap < 0.002 or np.linalg.norm(chaser.wrench[:3]) > 2.0
    if braking_approach.coasting:  # (for good: the bounce is the spacecraft's)
        return np.zeros(6), np.zeros(6)
    want = np.clip(0.01 + 1.0 * gap, 0.01, 0.05)  # m/s: a speed that falls with the gap
    rel = chaser.twist[:3] - target.twist[:3]
    force = chaser.mass * 6.0 * (np.array([want, 0.0, 0.0]) - rel)  # a proportional loop on the relative velocity
    return np.concatenate([force, np.zeros(3)]), np.zeros(6)


for method in ("model", "none"):
    braking_approach.coasting = False
    d = Docking({"compensation": method, "delay": 0.004, "duration": 4.0, "contact": {"gap": 0.03},
                 "chaser": {"velocity": [0, 0, 0, 0, 0, 0]}}, controller=braking_approach)
    log = d.run()
    s = log.summary
    v = log.column("chaser_vx") - log.column("target_vx")
    touch = int(np.flatnonzero(log.column("contact_force") > 0)[0])
    print(f"{method:>6}: closing at {v[touch - 2] * 100:.2f} cm/s at contact, restitution {s['restitution']:.4f} "
          f"for an ideal {restitution_1dof(1e5, 600.0, 500.0, 800.0):.4f}")
