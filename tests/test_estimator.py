"""The contact estimator against laws it knows and laws it does not: exact recovery, the family's
choice, robustness to samples no penetration explains."""

import numpy as np
import pytest

from rss_pin.simulator.contact import ContactLaw
from rss_pin.simulator.estimator import ContactEstimator


def _touch(law, d0=0.0, n=600, depth=1.5e-3, seed=0):
    """A calibration touch's samples: a press to ``depth`` past ``d0`` and an oscillation of 40 % of it
    at 3 Hz, the force from ``law`` (a :class:`ContactLaw`)."""
    t = np.linspace(0.0, 4 / 3.0, n)
    s = depth * (1.0 + 0.4 * np.sin(2 * np.pi * 3.0 * t))
    ds = depth * 0.4 * 2 * np.pi * 3.0 * np.cos(2 * np.pi * 3.0 * t)
    f = np.array([law.normal_force(si, dsi, 0.002) for si, dsi in zip(s, ds, strict=True)])
    return s + d0, ds, f


@pytest.mark.parametrize("law,family,coef", [
    (ContactLaw(2.5e5, 900.0), "linear", (2.5e5, 900.0)),
    (ContactLaw(1e7, 3e6, "hunt-crossley"), "power", (1e7, 3e6)),
    (ContactLaw(3e8, 1e8, "power", exponent=2.7), "power", (3e8, 1e8)),
    (ContactLaw(1e5, 600.0, "stiffening", depth=1e-3), "stiffening", (1e5, 1e5 / 1e-3 ** 2, 600.0)),
])
def test_the_law_is_recovered_exactly_with_its_family(law, family, coef):
    """Noise-free, each family's own law comes back: the family (of least BIC), its coefficients,
    the meeting point, and a power law's exponent -- 2.7 too, sought continuously (no grid's edge)."""
    est = ContactEstimator()
    out = est.fit(*_touch(law, d0=0.003))
    assert out["law"] == family
    np.testing.assert_allclose(est.coef, coef, rtol=1e-5)
    assert est.meeting == pytest.approx(0.003, abs=1e-9)
    if family == "power":
        assert est.exponent == pytest.approx(law.array[3], abs=1e-4)
    d, dd, f = _touch(law, d0=0.003, n=50, seed=1)
    np.testing.assert_allclose([est.force(a, b) for a, b in zip(d, dd, strict=True)], f, rtol=1e-5, atol=1e-6)
    assert est.force(0.003 - 1e-4, 0.1) == 0.0  # before the surfaces meet: nothing
    assert est.force(0.004, -10.0) == 0.0  # never pulls


def test_a_law_outside_the_families_is_met_where_it_was_touched():
    """An exponential spring, none of the families: the chosen one's force stays within 2 % of the
    law's over the touch's range."""
    def force(s, ds):
        return max(0.0, 2e3 * (np.exp(s / 8e-4) - 1.0) + 500.0 * ds) if s > 0 else 0.0

    t = np.linspace(0.0, 4 / 3.0, 600)
    s = 1.5e-3 * (1.0 + 0.4 * np.sin(2 * np.pi * 3.0 * t))
    ds = 1.5e-3 * 0.4 * 2 * np.pi * 3.0 * np.cos(2 * np.pi * 3.0 * t)
    f = np.array([force(a, b) for a, b in zip(s, ds, strict=True)])
    est = ContactEstimator()
    est.fit(s, ds, f)
    got = np.array([est.force(a, b) for a, b in zip(s, ds, strict=True)])
    assert np.abs(got - f).max() < 0.02 * f.max()


def test_samples_no_penetration_explains_move_nothing():
    """Issue 34's case: a clean touch, then a 3 N sample at d = -0.1 m and a burst of 20 N residuals
    in and out of contact: the meeting point does not move, the stiffness by less than 1 %, and the
    model pushes nothing at 5 cm of separation."""
    law = ContactLaw(1e5, 600.0)
    est = ContactEstimator()
    est.fit(*_touch(law))
    k0, d0 = est.stiffness, est.meeting
    est.update(-0.1, 0.0, 3.0)
    assert est.meeting == d0 and est.stiffness == k0 and est.rejected == 1
    rng = np.random.default_rng(4)
    for _ in range(200):  # a jolting launch: forces of 5-20 N whatever the penetration
        dd = rng.uniform(-0.05, 0.05)
        d = rng.uniform(-0.09, 0.002)
        est.update(d, dd, law.normal_force(d, dd) + rng.uniform(5.0, 20.0) * rng.choice([-1.0, 1.0]))
    assert est.meeting == d0
    assert est.stiffness == pytest.approx(k0, rel=0.01)
    assert est.force(-0.05, 0.05) == 0.0


def test_without_a_touch_the_law_is_fitted_from_the_first_contact():
    est = ContactEstimator()
    for d, dd, f in zip(*_touch(ContactLaw(2.5e5, 900.0), d0=0.001), strict=True):
        est.update(d, dd, f)
    assert est.family == "linear"
    assert est.stiffness == pytest.approx(2.5e5, rel=1e-6) and est.meeting == pytest.approx(0.001, abs=1e-9)


def test_too_few_samples_fit_nothing():
    est = ContactEstimator()
    assert est.fit([0.001] * 5, [0.0] * 5, [10.0] * 5)["law"] is None
    assert not est.ready and est.force(0.01, 0.0) == 0.0


def test_estimator_finds_coulomb_friction_from_a_slide_and_none_from_noise():
    # a contact that sticks, then slides: the tangential force reaches mu f only while it slides
    rng = np.random.default_rng(3)
    est = ContactEstimator()
    f = 200.0 * np.sin(np.linspace(0.05, np.pi - 0.05, 60))
    slip = np.linspace(0.0, 3e-3, 60)  # the regularised law's: mu f min(1, slip / 1 mm/s)
    for fi, si in zip(f, slip, strict=True):
        est.update_friction(fi, 0.25 * fi * min(1.0, si / 1e-3) + abs(rng.normal(0.0, 0.3)))
    assert est.friction == pytest.approx(0.25, abs=0.01)
    # a frictionless contact: the sensors' noise alone stays below the floor
    quiet = ContactEstimator()
    for fi in f:
        quiet.update_friction(fi, abs(rng.normal(0.0, 0.3)) * np.sqrt(2))
    assert quiet.friction == 0.0
    # samples at forces the noise dominates never count
    weak = ContactEstimator()
    weak.update_friction(5.0, 2.0)
    assert weak.friction == 0.0
