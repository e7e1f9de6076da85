"""The calibration touch (rss_pin.simulator.calibration): it ends, whatever the lab does."""

import numpy as np
import pytest

from rss_pin.errors import PreparationError
from rss_pin.simulator.calibration import SQUEEZE_TIME, CalibrationTouch
from rss_pin.simulator.loop import Docking

SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}


def test_a_press_steered_through_a_residual_that_flips_each_tick_ends_on_its_law(monkeypatch):
    # a jitter's residual in contact: +-15 N on the sensed normal force, its sign flipping every
    # tick (steered by each sample, the press backed off and pushed on in turn and never settled:
    # the touch ran out its 120 s); steered by the mean of its last samples, and stopped after
    # SQUEEZE_TIME at the latest, it ends, and the law comes out of the samples all the same
    real = Docking._measure
    tick = {"k": 0}

    def measure(self, runs, smp, t):
        d, dd, f, n = real(self, runs, smp, t)
        tick["k"] += 1
        return d, dd, f + (15.0 if tick["k"] % 2 else -15.0) * (f > 20.0), n

    monkeypatch.setattr(Docking, "_measure", measure)
    d = Docking(SHORT)
    cal = d.calibration
    assert cal["failure"] is None and cal["truth"]["contacts"] == 1
    assert cal["duration"] < 5.6 + SQUEEZE_TIME  # (a clean touch here: 5.6 s)
    assert cal["stiffness"] == pytest.approx(1e5, rel=0.05)


def test_a_press_that_never_settles_is_stopped_where_it_is_after_its_time(monkeypatch):
    # a press steered by a force that never reaches its band (a residual of +-40 N, beyond the
    # dead band the free residual allows: none before the onset): stopped after SQUEEZE_TIME, it
    # then oscillates from where it stands, and the touch ends
    real = Docking._measure
    state = {"k": 0}
    squeezing = []

    def measure(self, runs, smp, t):
        d, dd, f, n = real(self, runs, smp, t)
        state["k"] += 1
        return d, dd, f + (40.0 if f > 20.0 and state["k"] % 2 else 0.0), n

    real_squeeze = CalibrationTouch._squeeze

    def squeeze(self, t, d, f):
        squeezing.append(self.t_squeeze)
        return real_squeeze(self, t, d, f)

    monkeypatch.setattr(Docking, "_measure", measure)
    monkeypatch.setattr(CalibrationTouch, "_squeeze", squeeze)
    d = Docking(SHORT)
    assert max(squeezing) <= SQUEEZE_TIME + 0.05
    assert d.calibration["failure"] is None and d.calibration["truth"]["contacts"] == 1


def test_a_touch_the_platform_cannot_carry_to_the_face_stops_and_says_why():
    # 2.3 m to the face with the aux held: the slide's hexapod runs out of reach on the way (the
    # touch sat at its edge until its 120 s were out); it backs off and names the platform
    with pytest.raises(PreparationError, match=r"calibration: the slide platform cannot carry the probe further "
                                               r"towards the face with its aux held \(its commands saturated \d"):
        Docking({"duration": 1.0, "compensation": "none", "contact": {"gap": 2.3}})


def test_the_touch_runs_with_the_hexapods_at_neutral_and_the_run_where_its_allocation_rests(monkeypatch):
    from rss_pin.simulator.emulator import PlateFK

    seen = {}
    real = CalibrationTouch.__init__

    def init(self, docking, runs, **kw):
        seen.update({s: (r.ctl.aux, r.ctl.p.copy()) for s, r in runs.items()})
        real(self, docking, runs, **kw)

    monkeypatch.setattr(CalibrationTouch, "__init__", init)
    d = Docking(SHORT)
    P, side = d.lab.chaser.platform, d.lab.chaser
    np.testing.assert_allclose(seen["chaser"][1], P.neutral_position, atol=1e-12)  # the touch: at neutral
    aux, offset = d.run_start["chaser"]
    assert aux < seen["chaser"][0] - 0.5 and offset[0] > 0.5  # (the workspace strategy: the hexapod's share)
    assert d.run_start["target"] == (0.0, None)  # (the target's aux mid-track: at its rest already)
    q = d.start_joints("chaser")
    assert q[0] == aux == d.aux0["chaser"]
    # the run's joints put the plate, and so the spacecraft, where the touch's did
    B = side.T_L0 * PlateFK(P)(q) * side.T_PB
    np.testing.assert_allclose(B.translation, d.B0["chaser"].translation, atol=1e-9)
    np.testing.assert_allclose(B.rotation, d.B0["chaser"].rotation, atol=1e-9)
