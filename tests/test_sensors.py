"""The sensors' delays, measured from the probe (rss_pin.simulator.sensors)."""

import math

import pytest

from rss_pin.simulator.loop import Docking

SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}


def _measured(**lab):
    d = Docking({**SHORT, "delay": 0.004, "servo_lag": 0.003, **lab}, calibrate=False, prepare=False)
    d.measure_response()
    return d


def test_a_sensor_read_once_a_tick_reads_the_inertia_and_the_contact_as_the_compensation_times_them():
    d = _measured()
    assert abs(d.sensor_delay) < 2e-5 and abs(d.contact_delay) < 2e-5


@pytest.mark.parametrize("cutoff", [100.0, 300.0])
def test_a_low_pass_sensor_s_contact_delay_is_its_group_delay(cutoff):
    # a first-order low-pass sampling at 8 kHz: its group delay 1/omega_c, and the emulated sensor's
    # own sample (its inertia is the change of the twists a sample back, its contact of that time)
    rate = 8000.0
    d = _measured(sensor_filter=cutoff, sensor_rate=rate)
    assert d.contact_delay == pytest.approx(1.0 / (2.0 * math.pi * cutoff) + 1.0 / rate, abs=1e-4)
    # the compensation's twist over a tick and its change stand half a tick and a tick behind what
    # a fast sensor reads: against them, the inertia's reading leads its contact's by that much
    assert d.contact_delay - d.dt < d.sensor_delay < d.contact_delay - 0.5 * d.dt


def test_the_mean_over_a_loop_period_delays_the_contact_half_a_period():
    rate = 8000.0
    d = _measured(sensor_filter="mean", sensor_rate=rate)
    assert d.contact_delay == pytest.approx(0.5 * d.dt + 1.0 / rate, abs=1e-4)
