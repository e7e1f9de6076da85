"""The ideal a run is measured against starts from the run's own state at first contact: it holds
whatever the user's controller did before, against a 1-DoF integration of the law at the contact
velocity the log shows."""

import numpy as np
import pytest

from rss_pin.simulator.contact import ContactLaw, restitution_1dof
from rss_pin.simulator.loop import dock

M_C, M_T = 500.0, 800.0  # the defaults' masses [kg]


def one_dof_restitution(law: ContactLaw, v0: float, m1: float = M_C, m2: float = M_T) -> float:
    """``e`` of a central impact at ``v0`` under ``law``: RK4 on the penetration, reduced mass."""
    mu = m1 * m2 / (m1 + m2)
    h = 1e-6
    d, dd = 0.0, v0

    def acc(d, dd):
        return -law.normal_force(d, dd) / mu if d > 0 else 0.0

    for _ in range(10_000_000):
        k1 = (dd, acc(d, dd))
        k2 = (dd + 0.5 * h * k1[1], acc(d + 0.5 * h * k1[0], dd + 0.5 * h * k1[1]))
        k3 = (dd + 0.5 * h * k2[1], acc(d + 0.5 * h * k2[0], dd + 0.5 * h * k2[1]))
        k4 = (dd + h * k3[1], acc(d + h * k3[0], dd + h * k3[1]))
        d += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dd += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if d < 0:
            return -dd / v0
    raise AssertionError("no parting")


def closing_at_contact(log) -> float:
    """The relative x velocity two ticks before the first contact (the summary's window)."""
    touch = int(np.flatnonzero((log.column("contact_force") > 0) | (np.abs(log.column("applied_contact")) > 1))[0])
    return float(log.column("chaser_vx")[touch - 2] - log.column("target_vx")[touch - 2])


def brake_from_rest(t, chaser, target):
    """A user's controller: from rest, speed up to 3 cm/s, then brake to 1.5 cm/s; cut at contact."""
    if np.linalg.norm(chaser.wrench[:3]) > 2.0 or brake_from_rest.touched:
        brake_from_rest.touched = True
        return np.zeros(6), np.zeros(6)
    want = 0.03 if t < 1.0 else 0.015
    rel = chaser.twist[0] - target.twist[0]
    return np.array([chaser.mass * 3.0 * (want - rel), 0, 0, 0, 0, 0]), np.zeros(6)


HUNT = {"law": "hunt-crossley", "stiffness": 1e6, "damping": 3e5}


@pytest.mark.parametrize("config,law", [
    # the run: approach at 1 cm/s, a law whose restitution depends on the speed
    ({"controller": "approach", "controller_args": {"speed": 0.01}, "duration": 8.0,
      "contact": {"gap": 0.06, **HUNT}}, ContactLaw(1e6, 3e5, law="hunt-crossley")),
    ({"controller": "approach", "controller_args": {"speed": 0.01}, "duration": 8.0, "contact": {"gap": 0.06}},
     None),
])
def test_the_ideal_starts_at_the_contact_the_controller_made(config, law):
    log = dock(config)
    s = log.summary
    v0 = closing_at_contact(log)
    assert v0 == pytest.approx(0.01, abs=1e-3)  # the controller's speed, not the configured 5 cm/s
    truth = restitution_1dof(1e5, 600.0, M_C, M_T) if law is None else one_dof_restitution(law, v0)
    assert s["restitution_ideal"] == pytest.approx(truth, abs=0.002)
    assert s["restitution"] == pytest.approx(s["restitution_ideal"], abs=0.02)
    assert s["impulse_apart"] <= 0.02 and s["contact"] == "parted"


def test_a_controller_that_starts_from_rest_has_an_ideal():
    brake_from_rest.touched = False
    from rss_pin.simulator.loop import Docking

    d = Docking({"duration": 5.0, "chaser": {"velocity": [0, 0, 0, 0, 0, 0]}, "contact": {"gap": 0.05, **HUNT}},
                controller=brake_from_rest)
    log = d.run()
    ideal = d.ideal_of(log)
    assert d.ideal() is None  # from the configured start (at rest, no thrust) they never touch
    v0 = closing_at_contact(log)
    assert v0 == pytest.approx(0.015, abs=1e-3)
    truth = one_dof_restitution(ContactLaw(1e6, 3e5, law="hunt-crossley"), v0)
    assert ideal["restitution"] == pytest.approx(truth, abs=0.002)
    assert log.summary["restitution"] == pytest.approx(ideal["restitution"], abs=0.02)
    assert log.summary["impulse_apart"] <= 0.02


def test_station_keeping_into_the_face_is_measured_on_its_first_contact():
    """``station`` held 1 cm inside the face: it meets it, is pushed back, and its PD pushes it in
    again; the summary measures the first contact, its ideal replays the thrust the run applied."""
    log = dock({"controller": "station", "controller_args": {"offset": [-3.59, 0.0, 0.0], "frequency": 0.1},
                "duration": 6.0, "contact": {"gap": 0.03}})
    s = log.summary
    assert s["contacts"] >= 2 and s["contact"] in ("parted", "ongoing")
    assert s["restitution"] is not None
    assert s["restitution"] == pytest.approx(s["restitution_ideal"], abs=0.02)
    assert s["impulse_apart"] <= 0.02


def test_bodies_that_never_touch_say_so():
    import subprocess
    import sys

    log = dock({"duration": 0.5})
    assert log.summary["contact"] == "none" and log.summary["restitution_ideal"] is None
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", "/dev/stdin", "--out", "/tmp/none.parquet"],
                         input="duration: 0.5\n", capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "no restitution: the bodies never touched in its 0.5 s" in out.stderr
