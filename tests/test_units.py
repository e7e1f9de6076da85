"""The units of summaries and configurations: every figure has no NaN in JSON, every key its unit."""

import json
import math

from rss_pin.units import DOCK, DOCK_CONFIG, label, unit_of, with_units


def test_a_summary_has_no_nan_at_any_depth_and_says_its_units():
    s = with_units({"restitution": math.nan, "peak_force": 12.5, "after": {"chaser": [1.0, math.inf]},
                    "levers": (0.1, math.nan), "note": "x"}, DOCK)
    assert s["restitution"] is None and s["after"]["chaser"] == [1.0, None] and s["levers"] == (0.1, None)
    assert s["units"] == {"restitution": "1", "peak_force": "N", "after": DOCK["after"]}
    json.loads(json.dumps(s, allow_nan=False))  # (strict JSON)


def test_a_vector_element_has_its_own_unit_and_an_unknown_key_none():
    assert unit_of("chaser.velocity[2]", DOCK_CONFIG) == "m/s"
    assert unit_of("target.velocity[5]", DOCK_CONFIG) == "rad/s"
    assert unit_of("chaser.wrench[4]", DOCK_CONFIG) == "N m"
    assert unit_of("chaser.velocity", DOCK_CONFIG) == "m/s, rad/s"  # (the whole vector)
    assert unit_of("chaser.velocity[9]", DOCK_CONFIG) == "m/s, rad/s"  # (past its end: the vector's)
    assert unit_of("params.kp", DOCK_CONFIG) is None
    assert label("contact.damping", DOCK_CONFIG) == "contact.damping [N s/m]"
    assert label("params.kp", DOCK_CONFIG) == "params.kp"
