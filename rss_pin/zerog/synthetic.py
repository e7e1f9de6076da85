"""Synthetic sensor logs for tests and notebooks, from Pinocchio models.

* :func:`ur20_payload` -- the paper's mounted hardware: a UR10 from ``example-robot-data``, its link
  masses and inertias scaled to a UR20's 64 kg (Universal Robots' UR20 data sheet) and posed
  rigidly, on a 15.5 kg mount: 79.5 kg, as in the paper.
* :func:`paper_program` -- Section III-C: roll, pitch, yaw each in {-30, -15, 0, 15, 30} deg, all
  125 combinations, visited in a serpentine order with minimum-jerk moves and holds.
* :func:`dynamic_program` -- a multi-sine motion in all six axes within the leg and speed limits,
  which makes the inertia identifiable.
* :func:`make_log` -- the sensor log of a program: the true motion through Pinocchio's RNEA, plus
  sensor biases and noise, encoder noise on the logged pose, and external pushes with their true
  wrench.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import OutOfRangeError
from ..platform.kinematics import leg_lengths_batch, reachable_batch
from ..platform.model import Platform
from ..spatial import in_range, rpy_to_matrix_batch
from .payload import GRAVITY, Compensator, PayloadInertia

UR20_ARM_MASS = 64.0  # kg, UR20 data sheet
MOUNT_MASS = 15.5  # kg: 79.5 kg in all, the paper's figure
UR10_POSE = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])  # elbow up, folded


def ur10_urdf() -> Path:
    """The UR10 URDF that the ``example-robot-data`` wheel ships (it has no Python loader).

    Returns:
        The file's path.

    Raises:
        FileNotFoundError: ``example-robot-data`` is not installed.
    """
    rel = Path("cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur10_robot.urdf")
    for base in map(Path, sys.path):
        if (base / rel).exists():
            return base / rel
    raise FileNotFoundError(f"{rel} not found on sys.path: is example-robot-data installed?")


def ur20_payload(platform: Platform, q_arm=UR10_POSE, mount_radius=0.18, mount_height=0.12) -> PayloadInertia:
    """The mounted hardware's mass properties in the sensor frame {S}: a UR20-like arm on a mount.

    Args:
        platform: The platform the hardware is mounted on.
        q_arm: The arm's joint angles [rad].
        mount_radius: The mount's radius [m].
        mount_height: The mount's height [m].

    Returns:
        The payload.
    """
    model = pin.buildModelFromUrdf(str(ur10_urdf()))
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q_arm, float))
    arm = pin.Inertia.Zero()
    for i in range(1, model.njoints):
        arm += data.oMi[i].act(model.inertias[i])
    k = UR20_ARM_MASS / arm.mass
    arm = pin.Inertia(arm.mass * k, arm.lever, arm.inertia * k)  # every link scaled alike
    m, r, h = MOUNT_MASS, mount_radius, mount_height
    mount = pin.Inertia(m, np.array([0.0, 0.0, h / 2]),
                        np.diag([m * (3 * r * r + h * h) / 12, m * (3 * r * r + h * h) / 12, m * r * r / 2]))
    # the mount sits on the flange; the arm's base on top of the mount
    M_S_flange = platform.sensor_placement.actInv(platform.mount_placement)
    total = M_S_flange.act(mount + pin.SE3(np.eye(3), np.array([0.0, 0.0, h])).act(arm))
    return PayloadInertia(total.mass, total.lever, total.inertia)


def ur20_solids(platform: Platform, q_arm=UR10_POSE, mount_radius=0.18, mount_height=0.12, radius=0.075):
    """The shape of :func:`ur20_payload`'s hardware, for drawing.

    Args:
        platform: The platform the hardware is mounted on.
        q_arm: The arm's joint angles [rad].
        mount_radius: The mount's radius [m].
        mount_height: The mount's height [m].
        radius: The links' cylinders' radius [m].

    Returns:
        ``[(placement in {S}, radius, length)]``: the mount, and a cylinder between consecutive
        joints, each along its placement's z axis and centred on its origin.
    """
    model = pin.buildModelFromUrdf(str(ur10_urdf()))
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q_arm, float))
    pin.updateFramePlacements(model, data)
    M_S_flange = platform.sensor_placement.actInv(platform.mount_placement)
    base = M_S_flange * pin.SE3(np.eye(3), np.array([0.0, 0.0, mount_height]))
    out = [("mount", M_S_flange * pin.SE3(np.eye(3), np.array([0.0, 0.0, mount_height / 2])), mount_radius,
            mount_height)]
    points = [np.zeros(3)] + [data.oMi[i].translation for i in range(1, model.njoints)]
    if model.existFrame("tool0"):
        points.append(data.oMf[model.getFrameId("tool0")].translation)
    for k, (a, b) in enumerate(zip(points[:-1], points[1:], strict=True)):
        L = float(np.linalg.norm(b - a))
        if L < 1e-6:
            continue
        z = (b - a) / L
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        out.append((f"link{k}", base * pin.SE3(R, 0.5 * (a + b)), radius, L))
    return out


@dataclass
class Program:
    """An excitation program: ``pose(t) -> (p, R)`` of {P} in {0} over ``[0, duration]``."""

    name: str
    duration: float
    offsets: callable  # t (N,) -> (N, 6) offsets of {P} from neutral in {C}
    platform: Platform

    def poses(self, t: np.ndarray):
        """The program's poses at sample times.

        Args:
            t: The times [s].

        Returns:
            ``(p, R, (p_C, R_C))``: positions and rotations of {P} in {0}, and the same in {C}.
        """
        off = self.offsets(np.asarray(t, float))
        P = self.platform
        pc = P.neutral_position + off[:, :3]
        Rc = rpy_to_matrix_batch(off[:, 3:]) @ P.neutral_rotation
        o, R_c = P.carriage_pose(0.0)
        return o + pc @ R_c.T, np.einsum("ij,njk->nik", R_c, Rc), (pc, Rc)

    def check(self, rate: float = 250.0) -> dict:
        """The program's reachability and peak leg speed, sampled.

        Args:
            rate: The sampling rate [Hz].

        Returns:
            ``{"reachable", "peak_leg_speed", "leg_speed_limit"}``.
        """
        t = np.arange(0.0, self.duration, 1.0 / rate)
        _, _, (pc, Rc) = self.poses(t)
        ok = reachable_batch(self.platform, pc, Rc)
        L = leg_lengths_batch(self.platform, pc, Rc)
        speed = np.abs(np.diff(L, axis=0)).max() * rate
        return {"reachable": bool(ok.all()), "peak_leg_speed": float(speed),
                "leg_speed_limit": float(self.platform.leg_velocity.min())}


def _min_jerk(s):
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s * s)


def paper_program(platform: Platform, move: float = 1.5, hold: float = 0.5) -> Program:
    """The paper's program: all 125 roll/pitch/yaw combinations of {-30, -15, 0, 15, 30} deg, in serpentine order.

    Args:
        platform: The platform.
        move: Each move's length [s] (minimum jerk).
        hold: Each hold's length [s].

    Returns:
        The program.
    """
    a = np.radians([-30.0, -15.0, 0.0, 15.0, 30.0])
    seq = []
    for i, r in enumerate(a):
        ps = a if i % 2 == 0 else a[::-1]
        for j, p in enumerate(ps):
            ys = a if (i * 5 + j) % 2 == 0 else a[::-1]
            seq += [(r, p, y) for y in ys]
    targets = np.array([(0.0, 0.0, 0.0)] + seq)  # start at neutral
    # each move takes `move` per 15 deg of its largest angle change (the first, from neutral, is long)
    steps = np.abs(np.diff(targets, axis=0)).max(axis=1) / math.radians(15.0)
    moves = move * np.maximum(1.0, steps)
    starts = np.concatenate([[0.0], np.cumsum(moves + hold)])

    def offsets(t):
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(seq) - 1)
        s = _min_jerk((t - starts[k]) / moves[k])
        rpy = targets[k] + (targets[k + 1] - targets[k]) * s[:, None]
        out = np.zeros((len(t), 6))
        out[:, 3:] = rpy
        return out

    return Program("paper", float(starts[-1]), offsets, platform)


def dynamic_program(platform: Platform, duration: float = 60.0, scale: float = 1.0) -> Program:
    """A multi-sine in all six axes, within the leg and speed limits.

    The frequencies are distinct, 0.035-0.3 Hz, ramped in and out; :meth:`Program.check` says it
    stays within the limits, and the tests hold it.

    Args:
        platform: The platform.
        duration: Its length [s].
        scale: The amplitudes' scale.

    Returns:
        The program.
    """
    duration = in_range(duration, "duration", 0.0, 1e6, open_lower=True)
    scale = in_range(scale, "scale", 0.0, 1.0)
    amp = scale * np.array([0.15, 0.15, 0.10, math.radians(28), math.radians(28), math.radians(30)])
    # distinct frequencies, scaled so the fastest leg stays within ~90 % of its speed limit
    freqs = 0.7 * np.array([[0.07, 0.31], [0.11, 0.37], [0.13, 0.41], [0.17, 0.43], [0.19, 0.29], [0.23, 0.05]])
    phase = np.array([[0.0, 1.1], [0.7, 2.3], [1.9, 0.4], [2.8, 1.6], [0.3, 2.9], [1.2, 0.8]])

    def offsets(t):
        ramp = _min_jerk(np.minimum(t, duration - t) / 3.0)[:, None]
        s = (np.sin(2 * math.pi * freqs[None, :, 0] * t[:, None] + phase[None, :, 0])
             + 0.5 * np.sin(2 * math.pi * freqs[None, :, 1] * t[:, None] + phase[None, :, 1])) / 1.5
        return ramp * amp * s

    return Program("dynamic", duration, offsets, platform)


def _true_motion(program: Program, t: np.ndarray, h: float = 1e-4):
    """Exact body twist and acceleration of {P} by central differences of the analytic program."""
    pw, Rw, _ = program.poses(t)
    pp, Rp, _ = program.poses(t + h)
    pm, Rm, _ = program.poses(t - h)
    v_w = (pp - pm) / (2 * h)
    a_w = (pp - 2 * pw + pm) / (h * h)
    w_b = np.array([pin.log3(Rm[k].T @ Rp[k]) for k in range(len(t))]) / (2 * h)
    # body angular acceleration from differences of the body angular velocity
    def wb(tt):
        _, Ra, _ = program.poses(tt + h)
        _, Rb, _ = program.poses(tt - h)
        return np.array([pin.log3(Rb[k].T @ Ra[k]) for k in range(len(tt))]) / (2 * h)
    al_b = (wb(t + h) - wb(t - h)) / (2 * h)
    v_b = np.einsum("nji,nj->ni", Rw, v_w)
    a_b = np.einsum("nji,nj->ni", Rw, a_w) - np.cross(w_b, v_b)
    return pw, Rw, np.hstack([v_b, w_b]), np.hstack([a_b, al_b])


@dataclass
class SensorLog:
    """A sensor log: times, pose of {P} in {0} (``position``, ``quaternion`` ``[w x y z]``), and
    ``wrench`` = F_S in {S}. ``truth`` holds the generator's ground truth when synthetic."""

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    wrench: np.ndarray
    truth: dict = field(default_factory=dict)

    @property
    def rotations(self) -> np.ndarray:
        from .estimation import quat_to_matrix_batch

        return quat_to_matrix_batch(self.quaternion)


def make_log(platform: Platform, payload: PayloadInertia, program: Program, rate: float = 250.0, *,
             force_bias=(4.0, -3.0, 6.0), torque_bias=(0.4, -0.6, 0.2), force_noise: float = 0.3,
             torque_noise: float = 0.03, position_noise: float = 2e-6, rotation_noise: float = 1e-5,
             pushes: int = 0, push_force: float = 60.0, seed: int = 0) -> SensorLog:
    """Sample a program into a synthetic sensor log (see the module docstring).

    Args:
        platform: The platform.
        payload: The mounted hardware's truth.
        program: The motion.
        rate: The sampling rate [Hz].
        force_bias: The sensor's force bias (3,) [N].
        torque_bias: The sensor's torque bias (3,) [N m].
        force_noise: The force noise's standard deviation [N].
        torque_noise: The torque noise's [N m].
        position_noise: The encoders' position noise [m].
        rotation_noise: Their rotation noise [rad].
        pushes: External pushes (half-sine, 0.6 s, a random direction, ``push_force`` at a point near
            0.3 m from the sensor origin), their true wrench in ``truth["F_ext"]``.
        push_force: The pushes' peak force [N].
        seed: The random generator's seed.

    Returns:
        The log, its ground truth in ``truth``.

    Raises:
        OutOfRangeError: The rate, the pushes, or the samples are out of range (a run with pushes
            needs more than 4.6 s).
    """
    rate = in_range(rate, "rate", 0.0, 1e5, open_lower=True)
    if isinstance(pushes, bool) or not isinstance(pushes, int | np.integer) or pushes < 0:
        raise OutOfRangeError("pushes", pushes, 0, None)
    if pushes and program.duration <= 4.6:  # each push lies within [2 s, duration - 2 s] and lasts 0.6 s
        raise OutOfRangeError("duration (with pushes)", program.duration, 4.6, None, open_lower=True)
    in_range(program.duration * rate, "duration x rate (samples)", 2.0, 5e7)
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, program.duration, 1.0 / rate)
    pw, Rw, v, a = _true_motion(program, t)
    comp = Compensator(payload, platform.sensor_placement, gravity=GRAVITY)
    F_dyn = np.array([comp.dynamic_wrench(Rw[k], v[k], a[k]) for k in range(len(t))])
    F_ext = np.zeros_like(F_dyn)
    for _ in range(pushes):
        t0 = rng.uniform(2.0, program.duration - 2.0)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        r = np.array([0.0, 0.0, 0.3]) + rng.normal(size=3) * 0.1
        shape = np.where((t >= t0) & (t < t0 + 0.6), np.sin(math.pi * (t - t0) / 0.6), 0.0)
        f = push_force * d
        F_ext += shape[:, None] * np.concatenate([f, np.cross(r, f)])[None]
    bias = np.concatenate([force_bias, torque_bias])
    noise = rng.normal(size=F_dyn.shape) * np.repeat([force_noise, torque_noise], 3)
    F_S = F_dyn + F_ext + bias + noise
    # encoder noise on the logged pose
    p_log = pw + rng.normal(size=pw.shape) * position_noise
    R_log = np.array([Rw[k] @ pin.exp3(rng.normal(size=3) * rotation_noise) for k in range(len(t))])
    q_log = np.array([pin.Quaternion(R).coeffs() for R in R_log])[:, [3, 0, 1, 2]]  # -> w x y z
    truth = {"v": v, "a": a, "F_dyn": F_dyn, "F_ext": F_ext, "bias": bias, "payload": payload,
             "position": pw, "rotation": Rw}
    return SensorLog(t, p_log, q_log, F_S, truth)


__all__ = ["Program", "SensorLog", "dynamic_program", "make_log", "paper_program", "ur10_urdf", "ur20_payload"]
