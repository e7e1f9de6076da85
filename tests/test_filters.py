"""The emulated sensors' filters against closed forms: step and ramp responses, the mean's weights."""

import math

import numpy as np
import pytest

from rss_pin.errors import ConfigError
from rss_pin.simulator.filters import SensorFilter, filter_spec


def _spec(value, rate=250.0):
    return filter_spec(value, "sensor_filter", "<test>", rate)


def test_a_first_order_lowpass_is_exact_for_a_ramp_at_any_sampling():
    """Input a ramp from t = 0: the first order's exact output is ``r (t - T (1 - e^(-t/T)))``, at
    irregular samples too (the input is taken linear between them, as the ramp is)."""
    f = SensorFilter(_spec({"kind": "lowpass", "cutoff": 50.0, "order": 1}), channels=2)
    T = 1 / (2 * math.pi * 50.0)
    f.update(0.0, [0.0, 0.0])
    rng = np.random.default_rng(0)
    t = 0.0
    for _ in range(200):
        t += rng.uniform(1e-4, 2e-3)
        y = f.update(t, [2.0 * t, -3.0 * t])
        want = t - T * (1 - math.exp(-t / T))
        np.testing.assert_allclose(y, [2.0 * want, -3.0 * want], atol=1e-12)
    assert f.group_delay == pytest.approx(T)


def test_a_butterworth_step_response_and_its_group_delay():
    fc = 100.0
    f = SensorFilter(_spec({"kind": "lowpass", "cutoff": fc, "order": 2}), channels=1)
    wn, z = 2 * math.pi * fc, 1 / math.sqrt(2)
    wd = wn * math.sqrt(1 - z * z)
    f.update(0.0, [0.0])
    f.update(1e-9, [1.0])  # a step (its rise over a nanosecond)
    for t in np.arange(1, 40) * 2.5e-4:
        y = f.update(t, [1.0])[0]
        want = 1 - math.exp(-z * wn * t) * (math.cos(wd * t) + z * wn / wd * math.sin(wd * t))
        assert y == pytest.approx(want, abs=1e-6)
    assert f.group_delay == pytest.approx(math.sqrt(2) / wn)


def test_the_mean_over_a_window_weights_each_sample_by_its_time():
    """A hardware's acceleration read as the change of speed between the middles of the sample
    intervals: the mean over a window of a signal that is 1 on one sample's interval and 0 elsewhere
    is that interval's share of the window, whatever the samples' times."""
    f = SensorFilter(_spec({"kind": "mean", "window": 0.004}), channels=1, rate=4000.0)
    f.update(0.0, [0.0])
    t, hs = 0.0, (1e-3, 5e-4, 1.5e-3, 1e-3, 1e-3, 2e-3, 5e-4)
    for h in hs[:-1]:
        t += h
        f.update(t, [0.0])
    y = f.update(t + hs[-1], [1.0])[0]
    assert y == pytest.approx(0.5 * (hs[-1] + hs[-2]) / 0.004, rel=1e-12)
    g = SensorFilter(_spec("mean"), channels=1, rate=4000.0)  # 4 ms: the loop's period
    g.update(0.0, [5.0])
    for k in range(1, 40):
        assert g.update(k * 2.5e-4, [5.0])[0] == pytest.approx(5.0)  # a constant stays itself
    ramp = SensorFilter(_spec("mean"), channels=1, rate=4000.0)
    ramp.update(0.0, [0.0])
    for k in range(1, 41):
        y = ramp.update(k * 2.5e-4, [k * 2.5e-4])[0]
    # the mean of a ramp's last 16 samples: its value (16 - 1) / 2 samples ago
    assert y == pytest.approx(40 * 2.5e-4 - 7.5 * 2.5e-4, abs=1e-12)
    assert g.group_delay == pytest.approx(0.002)


@pytest.mark.parametrize("value,key", [("median", "sensor_filter"), ({"kind": "lowpass"}, "sensor_filter.cutoff"),
                                       ({"kind": "lowpass", "cutoff": 0.1}, "sensor_filter.cutoff"),
                                       ({"kind": "lowpass", "cutoff": 100, "order": 3}, "sensor_filter.order"),
                                       ({"kind": "mean", "window": 0.0}, "sensor_filter.window"),
                                       ({"kind": "lowpass", "cutoff": 100, "gain": 2}, "sensor_filter"), (True, None)])
def test_a_bad_filter_is_refused_naming_its_key(value, key):
    with pytest.raises(ConfigError) as err:
        _spec(value)
    if key:
        assert key in str(err.value)


def test_a_sample_not_after_the_last_is_refused():
    f = SensorFilter(_spec(100.0), channels=1)
    f.update(0.0, [1.0])
    with pytest.raises(ValueError, match="not after"):
        f.update(0.0, [1.0])
