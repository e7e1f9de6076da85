"""Leg loads: a static case by hand, virtual work, the weight carried, and Pinocchio's constrained
dynamics of the closed chain."""

import numpy as np
import pinocchio as pin
import pytest

from rss_pin import _kernels as _k
from rss_pin.errors import SingularPoseError
from rss_pin.platform.kinematics import closed_configuration, inverse_jacobian, leg_vectors
from rss_pin.platform.loads import GRAVITY, LegLoads, leg_forces, peak, plate_inertia, plate_joint
from rss_pin.platform.model import load_platform
from rss_pin.simulator.emulator import unit_arrays
from rss_pin.simulator.lab import load_lab
from rss_pin.spatial import rpy_to_matrix
from rss_pin.zerog.payload import FastCompensator


@pytest.fixture(scope="module", params=["slide", "rotary"])
def platform(request):
    return load_platform(request.param)


def test_a_level_plate_under_its_weight_loads_every_leg_alike(platform):
    # by the hexapod's three-fold symmetry each leg carries a sixth of the load along z, so
    # f n_z = W / 6, with n_z the leg's vertical direction cosine
    p, R = platform.neutral_position, platform.neutral_rotation
    W = 5000.0
    f = leg_forces(platform, p, R, [0, 0, W, 0, 0, 0])
    d = leg_vectors(platform, p, R)
    n_z = d[:, 2] / np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(f, W / (6 * n_z), rtol=1e-12)
    assert (f > 0).all()  # holding a weight up: compression
    # ... and pulling the plate down puts them in tension
    assert (leg_forces(platform, p, R, [0, 0, -W, 0, 0, 0]) < 0).all()


def test_leg_forces_do_the_work_the_wrench_does(platform):
    # virtual work: f . (J^-1 twist) = W . twist for every twist
    rng = np.random.default_rng(3)
    for _ in range(5):
        p = platform.neutral_position + rng.uniform(-0.1, 0.1, 3)
        R = rpy_to_matrix(*rng.uniform(-0.15, 0.15, 3)) @ platform.neutral_rotation
        W = rng.normal(size=6) * [2000, 2000, 5000, 500, 500, 500]
        f = leg_forces(platform, p, R, W)
        J = inverse_jacobian(platform, p, R)
        for twist in rng.normal(size=(4, 6)):
            assert f @ (J @ twist) == pytest.approx(W @ twist, rel=1e-10, abs=1e-9)


def test_legs_carry_the_plate_and_the_hardware_at_rest(platform):
    lab = load_lab()
    side = lab.chaser if lab.chaser.platform.name == platform.name else lab.target
    hw = side.hardware
    loads = LegLoads(platform)
    comp = FastCompensator(hw, platform.sensor_placement)
    p = platform.neutral_position + [0.05, -0.03, 0.02]
    R = rpy_to_matrix(0.05, -0.08, 0.1) @ platform.neutral_rotation
    zero = np.zeros(6)
    F_S = comp.dynamic_wrench(R, zero, zero)  # at rest: the hardware's weight on the sensor
    f = loads.forces(p, R, R, zero, zero, F_S)
    n = leg_vectors(platform, p, R)
    n /= np.linalg.norm(n, axis=1)[:, None]
    # the forces along the legs sum to the weight of everything above them
    m = plate_inertia(platform).mass + hw.mass
    np.testing.assert_allclose(f @ n, -m * GRAVITY, rtol=1e-12, atol=1e-9)


def _light_legs(platform):
    """The platform's Pinocchio model with legs of negligible mass: the loads leave the legs' own
    weight and inertia out."""
    model = platform.model.copy()
    for j in platform.leg_v_index.ravel():
        jid = next(k for k in range(1, model.njoints) if model.joints[k].idx_v == j)
        model.inertias[jid] = pin.Inertia(1e-6, np.zeros(3), 1e-8 * np.eye(3))
    return model


def _accelerations(platform, model, q, tau):
    data = model.createData()
    cdatas = pin.StdVec_RigidConstraintData()
    for cm in platform.constraint_models:
        cdatas.append(cm.createData())
    pin.initConstraintDynamics(model, data, platform.constraint_models, cdatas)
    settings = pin.ProximalSettings(1e-14, 1e-12, 50)
    return pin.constraintDynamics(model, data, q, np.zeros(model.nv), tau, platform.constraint_models, cdatas,
                                  settings)


@pytest.mark.parametrize("accelerating", [False, True])
def test_the_closed_chain_moves_as_the_leg_forces_say(platform, accelerating):
    # Pinocchio's constrained forward dynamics of the whole closed chain, the legs driven by the
    # forces found here and the hardware's wrench (weight and a contact) on the plate, from rest:
    # the plate must stay put, or take the acceleration the forces were found for
    model = _light_legs(platform)
    loads = LegLoads(platform)
    p = platform.neutral_position + np.array([0.08, -0.05, 0.03])
    R = rpy_to_matrix(0.06, -0.1, 0.12) @ platform.neutral_rotation
    aux = 0.4 if platform.aux.kind == "prismatic" else 0.3
    q = closed_configuration(platform, p, R, aux)
    o, Rc = platform.carriage_pose(aux)
    R_0P = Rc @ R
    F_S = np.array([120.0, -40.0, -900.0, 30.0, 55.0, -12.0])  # what the hardware puts on the sensor
    a = np.array([0.3, -0.2, 0.4, 0.5, -0.3, 0.2]) if accelerating else np.zeros(6)
    f = loads.forces(p, R, R_0P, np.zeros(6), a, F_S)
    tau = np.zeros(model.nv)
    tau[platform.leg_v_index[:, 2]] = f  # each prismatic joint pushes its rod out by f
    pv = platform.plate_v_index
    X_SP = platform.sensor_placement.inverse().action
    tau[pv:pv + 6] = X_SP.T @ F_S  # the hardware's wrench on the plate, in {P}
    # the aux drive's force that keeps the carriage still (ddq is affine in it)
    ia = platform.aux.q_index
    d0 = _accelerations(platform, model, q, tau)
    tau1 = tau.copy()
    tau1[ia] = 1.0
    tau[ia] = -d0[ia] / (_accelerations(platform, model, q, tau1)[ia] - d0[ia])
    ddq = _accelerations(platform, model, q, tau)
    assert abs(ddq[ia]) < 1e-9
    np.testing.assert_allclose(ddq[pv:pv + 6], a, atol=1e-6)


def test_the_compiled_loads_equal_the_library_s(platform):
    lab = load_lab()
    side = lab.chaser if lab.chaser.platform.name == platform.name else lab.target
    comp = FastCompensator(side.hardware, platform.sensor_placement)
    geo, cst, st = unit_arrays(side, comp)
    p = platform.neutral_position + [0.02, 0.04, -0.03]
    R = rpy_to_matrix(-0.04, 0.07, 0.09) @ platform.neutral_rotation
    st[_k.U_P:_k.U_P + 3] = p
    st[_k.U_R:_k.U_R + 9] = R.ravel()
    Rw = rpy_to_matrix(0.0, 0.0, 0.2) @ R
    v, a = np.array([0.1, 0.0, -0.05, 0.02, 0.03, -0.01]), np.array([0.2, -0.1, 0.3, 0.1, -0.2, 0.05])
    F_S = np.array([50.0, 20.0, -700.0, 10.0, -5.0, 3.0])
    out = np.empty(6)
    _k.leg_forces_unit(st, geo, cst, Rw, v, a, F_S, out)
    np.testing.assert_allclose(out, LegLoads(platform).forces(p, R, Rw, v, a, F_S), rtol=1e-12, atol=1e-9)


def test_a_singular_pose_and_bad_input_are_refused(platform):
    p, R = platform.neutral_position, platform.neutral_rotation
    with pytest.raises(ValueError, match="wrench"):
        leg_forces(platform, p, R, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="wrench"):
        leg_forces(platform, p, R, [1, 2, 3])
    flat = platform.neutral_position.copy()
    # the plate flat in the base's plane with yaw: every leg in the plane, no vertical stiffness
    flat[2] = 0.0
    with pytest.raises(SingularPoseError):
        leg_forces(platform, flat, np.eye(3) * [1, 1, 1], [0, 0, 1, 0, 0, 0])
    assert plate_joint(platform) == platform.model.getJointId("plate_joint")


def test_peak_finds_the_first_leg_over_its_effort():
    f = np.array([[100.0, -200, 0, 0, 0, 0], [0, 0, 0, -3500, 0, 0], [4000, 0, 0, 0, 0, 0]])
    assert peak(f, np.full(6, 3000.0)) == (4000.0, 1, 3)
    assert peak(f, np.full(6, 5000.0)) == (4000.0, -1, -1)
