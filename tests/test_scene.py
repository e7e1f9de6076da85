"""rss_pin.viz.scene: the 3-D scene is Pinocchio's forward kinematics, placed in the lab.

Every node's pose on the viser server (its platform frame's placement times its own) is compared
with a fresh Pinocchio evaluation of the same configuration (``updateGeometryPlacements``), and the
visual geometry with the machine it stands for: a leg's cylinder and rod lie on the line from its
universal joint to its spherical joint, the plate's box at {P}, the hardware where the lab layout
puts it in {S}.
"""

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_reachable

from rss_pin.platform.kinematics import closed_configuration
from rss_pin.simulator.lab import load_lab
from rss_pin.viz.replay import open_server, stop_server
from rss_pin.viz.scene import LabScene, visual_model


@pytest.fixture(scope="module")
def lab():
    return load_lab()


@pytest.fixture(scope="module")
def scene(lab):
    server = open_server(port=0)
    yield LabScene(server, lab)
    stop_server(server)


def _oMg(platform, gm, q):
    data, gdata = platform.model.createData(), pin.GeometryData(gm)
    pin.forwardKinematics(platform.model, data, q)
    pin.updateGeometryPlacements(platform.model, data, gm, gdata)
    return {g.name: gdata.oMg[k] for k, g in enumerate(gm.geometryObjects)}


def test_visual_model_has_every_body(lab):
    for side in (lab.chaser, lab.target):
        gm = visual_model(side.platform, side)
        names = {g.name for g in gm.geometryObjects}
        links = {"world_0", "carriage_0", "plate_0", "fts_0"} | {f"leg{i}_{p}_0" for i in range(1, 7)
                                                                for p in ("cylinder", "rod")}
        assert links <= names
        assert {f"hardware_{s.name}" for s in side.solids} <= names
        assert len(side.solids) >= 2
    assert {s.name for s in lab.chaser.solids} >= {"probe", "arm_mount"}
    assert {s.name for s in lab.target.solids} == {"boom", "plate"}


def test_node_poses_equal_pinocchio_fk(scene, lab):
    """Random reachable configurations of both platforms: every node in {L} to 1e-9."""
    for trial in range(3):
        qs = {}
        for side in (lab.chaser, lab.target):
            P = side.platform
            p, R, _ = random_reachable(P, 1, seed=10 + trial)
            aux = 0.5 * (trial - 1) * (1.0 if P.aux.kind == "prismatic" else 2.0)
            qs[P.name] = closed_configuration(P, p[0], R[0], aux)
        scene.show(qs)
        nodes = scene.node_poses()
        count = 0
        for side in (lab.chaser, lab.target):
            P = side.platform
            for name, M in _oMg(P, scene.drawn[P.name].geometry, qs[P.name]).items():
                got = nodes[f"{P.name}/{name}"]
                want = side.T_L0 * M
                assert np.abs(got.translation - want.translation).max() < 1e-9, name
                assert np.abs(got.rotation - want.rotation).max() < 1e-9, name
                count += 1
        assert count == len(nodes)


def test_legs_lie_on_their_joints_line(scene, lab):
    """A leg's cylinder starts at its universal joint, its rod ends at its spherical joint, both
    along the line between them (the xacro's visuals on the closed chain)."""
    side = lab.chaser
    P = side.platform
    p, R, _ = random_reachable(P, 1, seed=3)
    q = closed_configuration(P, p[0], R[0], 0.7)
    M = _oMg(P, visual_model(P, side), q)
    o, Rc = P.carriage_pose(0.7)
    for i in range(6):
        a = o + Rc @ P.base_anchors[i]  # universal centre in {0}
        b = o + Rc @ (p[0] + R[0] @ P.top_anchors[i])  # spherical centre in {0}
        u = (b - a) / np.linalg.norm(b - a)
        cyl, rod = M[f"leg{i + 1}_cylinder_0"], M[f"leg{i + 1}_rod_0"]
        for g in (cyl, rod):
            assert np.abs(g.rotation[:, 2] - u).max() < 1e-9  # the solid's axis along the leg
        L_cyl = P.length_min[i] - 0.15
        L_rod = P.length_max[i] - P.length_min[i] + 0.20
        assert np.abs(cyl.translation - (a + 0.5 * L_cyl * u)).max() < 1e-9
        assert np.abs(rod.translation - (b - 0.5 * L_rod * u)).max() < 1e-9


def test_hardware_sits_in_the_sensor_frame(scene, lab):
    side = lab.target
    P = side.platform
    q = closed_configuration(P, P.neutral_position + [0.1, -0.05, 0.02], P.neutral_rotation, 0.3)
    data = P.model.createData()
    pin.framesForwardKinematics(P.model, data, q)
    S = data.oMf[P.model.getFrameId("fts")]
    M = _oMg(P, visual_model(P, side), q)
    for s in side.solids:
        want = S * s.placement
        got = M[f"hardware_{s.name}"]
        assert np.abs(got.translation - want.translation).max() < 1e-12
    # the target's plate box is the face: its centre a half thickness behind the face point
    plate = next(s for s in side.solids if s.name == "plate")
    assert np.isclose(plate.placement.translation[0] + plate.size[0] / 2, side.point_S[0])


def test_contact_arrow(scene):
    scene.show({}, (np.array([1.0, 0.0, 3.0]), np.array([1000.0, 0.0, 0.0])))
    assert scene.arrow.visible
    pts = np.asarray(scene.arrow.points)
    assert np.allclose(pts[0, 0], [1.0, 0.0, 3.0]) and np.allclose(pts[0, 1], [1.5, 0.0, 3.0])
    scene.show({}, (np.zeros(3), np.array([0.5, 0.0, 0.0])))  # below a newton: hidden
    assert not scene.arrow.visible
    scene.show({}, None)
    assert not scene.arrow.visible
