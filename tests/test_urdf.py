"""The xacro/YAML sources, the committed URDF, and the errors for malformed descriptions."""

import pinocchio as pin
import pytest
import yaml

from rss_pin import ModelError, load_platform
from rss_pin.platform import urdf as U


@pytest.mark.parametrize("name", U.PLATFORMS)
def test_committed_urdf_equals_fresh_expansion(name):
    assert (U.URDF_DIR / f"{name}.urdf").read_text() == U.expand(name)


@pytest.mark.parametrize("name", U.PLATFORMS)
def test_urdf_loads_in_pinocchio_and_yourdfpy(name):
    text = (U.URDF_DIR / f"{name}.urdf").read_text()
    U.validate(text, name)
    model = pin.buildModelFromXML(text)
    # aux (1) + six legs of u1 u2 p s1 s2 s3 (36) + free-flyer plate (7 / 6)
    assert (model.nq, model.nv) == (44, 43)
    assert model.existFrame("fts") and model.existFrame("payload_mount")


@pytest.mark.parametrize("name", U.PLATFORMS)
def test_every_body_has_plausible_mass(name):
    model = pin.buildModelFromXML((U.URDF_DIR / f"{name}.urdf").read_text())
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        assert inertia.mass > 0, model.names[i]
        assert (pin.Inertia(inertia).inertia.diagonal() > 0).all(), model.names[i]


def _write_geometry(tmp_path, mutate):
    doc = yaml.safe_load((U.URDF_DIR / "slide.yaml").read_text())
    mutate(doc)
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_yaml_geometry_loads_through_xacro(tmp_path):
    path = _write_geometry(tmp_path, lambda d: d["hexapod"].update(top_radius=0.95))
    P = load_platform(path)
    assert abs(float(((P.top_anchors[:, :2] ** 2).sum(axis=1) ** 0.5).max()) - 0.95) < 1e-12


def test_missing_key_is_named(tmp_path):
    path = _write_geometry(tmp_path, lambda d: d["hexapod"].pop("leg_length_max"))
    with pytest.raises(ModelError, match=r"hexapod\.leg_length_max: missing") as exc:
        load_platform(path)
    assert exc.value.element == "hexapod.leg_length_max" and str(path) in str(exc.value)


def test_bad_value_is_named(tmp_path):
    path = _write_geometry(tmp_path, lambda d: d["hexapod"].update(base_radius="wide"))
    with pytest.raises(ModelError, match=r"hexapod\.base_radius: must be a positive number, got 'wide'"):
        load_platform(path)


def test_a_misspelt_key_is_refused_not_ignored(tmp_path):
    path = _write_geometry(tmp_path, lambda d: d["hexapod"].update(leg_lenght_max=3.45))
    with pytest.raises(ModelError, match=r"leg_lenght_max: unknown key; expected one of .*hexapod\.leg_length_max"):
        load_platform(path)
    # the other aux type's keys are unknown too: a prismatic aux has no lower_deg
    path = _write_geometry(tmp_path, lambda d: d["aux"].update(lower_deg=-90))
    with pytest.raises(ModelError, match=r"aux\.lower_deg: unknown key"):
        load_platform(path)


@pytest.mark.parametrize("key, value", [("hexapod.base_radius", 1600.0), ("plate.size", [2300, 2300, 160]),
                                        ("sensor.xyz", [0, 0, 100]), ("aux.upper", 3000.0)])
def test_lengths_in_millimetres_are_flagged(tmp_path, key, value):
    section, name = key.split(".")
    path = _write_geometry(tmp_path, lambda d: d[section].update({name: value}))
    with pytest.raises(ModelError, match=rf"{key}: .* is it in millimetres\?"):
        load_platform(path)


def test_inverted_stroke_is_refused(tmp_path):
    path = _write_geometry(tmp_path, lambda d: d["hexapod"].update(leg_length_max=1.0))
    with pytest.raises(ModelError, match="leg_length_max"):
        load_platform(path)


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nhexapod: [1, 2\n")
    with pytest.raises(ModelError, match=r"line \d+"):
        load_platform(path)


def test_urdf_without_closures_is_refused(tmp_path):
    text = (U.URDF_DIR / "slide.urdf").read_text()
    start = text.index("<rss_pin_platform")
    end = text.index("</rss_pin_platform>") + len("</rss_pin_platform>")
    path = tmp_path / "open.urdf"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(ModelError, match="rss_pin_platform"):
        load_platform(path)


def test_urdf_with_missing_joint_is_named(tmp_path):
    text = (U.URDF_DIR / "slide.urdf").read_text().replace('actuator="leg3_p"', 'actuator="leg3_q"')
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(ModelError, match="joint 'leg3_q'"):
        load_platform(path)


def test_broken_xml_names_the_line(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'>\n<link name='a'>\n</robot>\n")
    with pytest.raises(ModelError, match="line 3"):
        load_platform(path)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ModelError, match="nothere.urdf"):
        load_platform(tmp_path / "nothere.urdf")


@pytest.mark.parametrize("old, new, says", [
    ('lower="-3.0" upper="3.0" velocity="1.0"', 'lower="3.0" upper="-3.0" velocity="1.0"',
     r"joint 'aux' <limit>: lower 3 m must be below upper -3 m"),
    ('lower="-3.0" upper="3.0" velocity="1.0"', 'lower="-3.0" upper="3.0" velocity="0"',
     r"joint 'aux' <limit velocity>: 0 must be positive"),
    ('universal_cone="0.6108652381980153"', 'universal_cone="-0.6"', r"universal_cone>: -0.6 rad is not an angle"),
    ('plate_yaw_limit="0.7853981633974483"', 'plate_yaw_limit="7"', r"plate_yaw_limit>: 7 rad is not an angle"),
])
def test_hand_edited_limits_that_no_machine_has_are_refused(tmp_path, old, new, says):
    text = (U.URDF_DIR / "slide.urdf").read_text()
    assert old in text
    path = tmp_path / "edited.urdf"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ModelError, match=says):
        load_platform(path)


def test_a_leg_whose_upper_limit_is_below_its_lower_is_named(tmp_path):
    text = (U.URDF_DIR / "slide.urdf").read_text()
    start = text.index('<joint name="leg3_p"')
    end = text.index("</joint>", start)
    leg = text[start:end].replace('lower="0"', 'lower="2.0"')
    path = tmp_path / "edited.urdf"
    path.write_text(text[:start] + leg + text[end:])
    with pytest.raises(ModelError, match=r"leg 3 \('leg3_p'\) <limit>: the leg's length range \[4, 3.45\] m"):
        load_platform(path)


def test_joint_limits_are_the_yaml_geometry():
    """``Platform.joint_limits``: aux then legs, in the YAML's own numbers (the slide's 6 m track and
    its legs' 2.00-3.45 m; the rotary's two turns end to end)."""
    import math

    import numpy as np

    lo, hi = load_platform("slide").joint_limits
    np.testing.assert_allclose(lo, [-3.0] + [2.0] * 6)
    np.testing.assert_allclose(hi, [3.0] + [3.45] * 6)
    lo, hi = load_platform("rotary").joint_limits
    assert lo[0] == pytest.approx(-2 * math.pi) and hi[0] == pytest.approx(2 * math.pi)
