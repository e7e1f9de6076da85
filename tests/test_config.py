"""The docking configuration: defaults, and every bad value named before anything runs."""

import pytest

from rss_pin.errors import ConfigError
from rss_pin.simulator.config import DEFAULTS, METHODS, dock_config
from rss_pin.simulator.loop import Docking


def test_defaults_are_the_issue_s():
    c = dock_config()
    assert c == dock_config({})
    assert (c["rate"], c["duration"], c["delay"], c["compensation"]) == (250.0, 6.0, 0.004, METHODS[0])
    assert c["contact"] == {**DEFAULTS["contact"]}
    assert c["chaser"]["mass"] == 500.0 and c["target"]["mass"] == 800.0


@pytest.mark.parametrize("user,key", [
    ({"colour": 1}, "colour"),
    ({"contact": {"stiffnes": 1.0}}, "contact.stiffnes"),
    ({"rate": "fast"}, "rate"),
    ({"rate": True}, "rate"),
    ({"duration": float("nan")}, "duration"),
    ({"delay": -0.001}, "delay"),
    ({"chaser": {"mass": -500.0}}, "chaser.mass"),
    ({"target": {"inertia": [1.0, 1.0, 5.0]}}, "target.inertia"),
    ({"chaser": {"velocity": [0.05, 0, 0]}}, "chaser.velocity"),
    ({"contact": {"gap": 0.0}}, "contact.gap"),
    ({"contact": {"gap": -0.01}}, "contact.gap"),
    ({"contact": {"damping": -1.0}}, "contact.damping"),
    ({"contact": {"law": "glue"}}, "contact.law"),
    ({"compensation": "magic"}, "compensation"),
    ({"orbit": {"mean_motion": 0.0}}, "orbit.mean_motion"),
    ({"orbit": 3}, "orbit"),
    ({"orbit": {"mean_motion": 0.1, "approach": "hbar"}}, "orbit.approach"),
    ({"orbit": {"mean_motion": 0.1, "apprach": "rbar"}}, "orbit"),
    ({"strategy": "guess"}, "strategy"),
    ({"chaser": 5}, "chaser"),
    # values no lab emulates: refused here, not deep in the run (issue 12)
    ({"chaser": {"velocity": [1e20, 0, 0, 0, 0, 0]}}, "chaser.velocity[0]"),
    ({"target": {"velocity": [0, 0, 0, 0, 0, -300.0]}}, "target.velocity[5]"),
    ({"servo_lag": 1e20}, "servo_lag"),
    ({"orbit": {"mean_motion": 1e20}}, "orbit.mean_motion"),
    ({"orbit": {"mean_motion": 200.0}}, "orbit.mean_motion"),  # 31 ms: under 8 ticks at 250 Hz
    ({"contact": {"stiffness": 1e20}}, "contact.stiffness"),
    ({"contact": {"damping": 1e20}}, "contact.damping"),
    ({"contact": {"friction": 1e20}}, "contact.friction"),
    # the lab's truths (issue 26)
    ({"contact": {"law": "power", "exponent": 3.5}}, "contact.exponent"),
    ({"contact": {"exponent": 0.5}}, "contact.exponent"),
    ({"servo_lag": -0.001}, "servo_lag"),
    ({"servo_bandwidth": 0.0}, "servo_bandwidth"),
    ({"servo_bandwidth": -5.0}, "servo_bandwidth"),
    ({"servo_damping_ratio": 0.0}, "servo_damping_ratio"),
    ({"delay_known": -0.001}, "delay_known"),
    ({"chaser": {"wrench": [1, 2, 3]}}, "chaser.wrench"),
    ({"target": {"wrench": [0, 0, float("nan"), 0, 0, 0]}}, "target.wrench[2]"),
    ({"target": {"wrench": [0, 0, 0, 0, "x", 0]}}, "target.wrench[4]"),
])
def test_bad_config_names_the_key(user, key):
    with pytest.raises(ConfigError) as err:
        dock_config(user)
    assert err.value.key == key


def test_a_pose_out_of_reach_is_refused_before_the_run():
    # a gap the slide's aux cannot open (its track ends at -3 m)
    with pytest.raises(ConfigError) as err:
        Docking({"contact": {"gap": 6.0}}, calibrate=False)
    assert err.value.key == "contact.gap" and "outside" in str(err.value)
    with pytest.raises(ConfigError) as err:
        Docking({"contact": {"offset": [0.0, 0.5]}}, calibrate=False)
    assert err.value.key == "contact.offset"


def test_yaml_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("rate: [1, 2\n")
    with pytest.raises(ConfigError, match="bad.yaml"):
        dock_config(bad)
    ok = tmp_path / "ok.yaml"
    ok.write_text("delay: 0.008\ncontact: {stiffness: 1.0e+6, damping: 3000}\n")
    c = dock_config(ok)
    assert c["delay"] == 0.008 and c["contact"]["stiffness"] == 1e6 and c["contact"]["gap"] == 0.10
