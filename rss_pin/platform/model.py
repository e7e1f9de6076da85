"""Platform models: URDF -> Pinocchio model + six loop closures, and the geometry read off it.

A :class:`Platform` is built from the URDF alone (:func:`load_platform`): the anchors, leg
strokes, cone limits, aux axis and frames are read from the Pinocchio model and the
``<rss_pin_platform>`` element, so the URDF is the single source of truth.

Frames: {0} world; {C} the aux carriage = hexapod base (the ``carriage`` link); {P} the top
plate (``plate``); {S} the force/torque sensor (``fts``), fixed in {P}; the payload mount
(``payload_mount``), fixed in {S}.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from ..spatial import as_finite, matrix_to_rpy, rpy_to_matrix
from . import urdf as _urdf

LEG_JOINTS = ("u1", "u2", "p", "s1", "s2", "s3")


@dataclass(frozen=True)
class AuxAxis:
    """The 7th axis: ``kind`` is ``"prismatic"`` [m] or ``"revolute"`` [rad].

    ``axis`` is the unit axis in {0}, ``axis_local`` the same axis in the joint's own frame;
    ``lower``/``upper`` the position limits; ``velocity`` the speed limit [m/s or rad/s];
    ``q_index`` its index in the Pinocchio configuration.
    """

    kind: str
    axis: np.ndarray
    axis_local: np.ndarray
    lower: float
    upper: float
    velocity: float
    q_index: int

    @property
    def hexapod_coordinate(self) -> str:
        """The hexapod coordinate aligned with this axis: ``"x"`` or ``"yaw"``."""
        return "x" if self.kind == "prismatic" else "yaw"


@dataclass(eq=False)
class Platform:
    """One 7-DoF platform: Pinocchio model, loop closures, geometry and limits (SI units).

    Attributes:
        name: ``"slide"``, ``"rotary"`` or the name in the URDF.
        source: The URDF (or geometry) file it was loaded from.
        model: The Pinocchio tree model (nq = 44, nv = 43).
        constraint_models: The six ``RigidConstraintModel(CONTACT_6D)`` loop closures
            (leg tip == plate socket), in leg order.
        aux: The auxiliary axis.
        base_anchors: ``(6, 3)`` universal-joint centres in {C} [m].
        top_anchors: ``(6, 3)`` spherical-joint centres in {P} [m].
        length_min, length_max: ``(6,)`` leg length limits, centre to centre [m].
        leg_velocity: ``(6,)`` actuator speed limits [m/s].
        leg_effort: ``(6,)`` actuator force limits [N], the URDF's prismatic ``effort`` (``inf``
            where it gives none).
        universal_axes: ``(6, 3)`` neutral leg directions in {C}: the universal cone axes.
        spherical_axes: ``(6, 3)`` the same directions in {P}: the spherical cone axes.
        universal_cone, spherical_cone: Largest angle of a leg from its cone axis [rad].
        yaw_limit: Largest yaw of {P} from neutral (the rpy yaw of ``R R0^T``) [rad]: a stand-in
            for leg-leg interference, which is not modelled.
        neutral_position, neutral_rotation: Pose of {P} in {C} at neutral.
        carriage_placement: ``pin.SE3`` of {C} in {0} at aux = 0.
        sensor_placement: ``pin.SE3`` of {S} in {P}.
        mount_placement: ``pin.SE3`` of the payload mount in {P}.
    """

    name: str
    source: Path
    model: pin.Model
    constraint_models: pin.StdVec_RigidConstraintModel
    aux: AuxAxis
    base_anchors: np.ndarray
    top_anchors: np.ndarray
    length_min: np.ndarray
    length_max: np.ndarray
    leg_velocity: np.ndarray
    universal_axes: np.ndarray
    spherical_axes: np.ndarray
    universal_cone: float
    spherical_cone: float
    yaw_limit: float
    neutral_position: np.ndarray
    neutral_rotation: np.ndarray
    carriage_placement: pin.SE3
    sensor_placement: pin.SE3
    mount_placement: pin.SE3
    # Pinocchio bookkeeping, used by kinematics.closed_configuration and the Jacobians.
    leg_q_index: np.ndarray = field(repr=False)  # (6, 6): u1 u2 p s1 s2 s3 of each leg
    leg_v_index: np.ndarray = field(repr=False)
    plate_q_index: int = field(repr=False)
    plate_v_index: int = field(repr=False)
    universal_rotations: np.ndarray = field(repr=False)  # (6, 3, 3) u-joint frames in {C}
    socket_rotations: np.ndarray = field(repr=False)  # (6, 3, 3) socket frames in {P}
    retracted_offset: np.ndarray = field(repr=False)  # (6,) prismatic joint offset
    urdf: str = field(default="", repr=False)  # the URDF text it was built from (visual geometry: rss_pin.viz)
    leg_effort: np.ndarray = field(default_factory=lambda: np.full(6, np.inf))

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)``, each ``(7,)``: the aux axis' position limits [m or rad], then the
        legs' length limits [m] -- the range of ``[aux, l1..l6]``."""
        return np.r_[self.aux.lower, self.length_min], np.r_[self.aux.upper, self.length_max]

    @property
    def stroke(self) -> np.ndarray:
        """Leg strokes ``length_max - length_min`` [m]."""
        return self.length_max - self.length_min

    def pose_from_offset(self, offset) -> tuple[np.ndarray, np.ndarray]:
        """The pose of {P} in {C} at an offset from neutral.

        ``p = p0 + [x, y, z]`` and ``R = Rz(yaw) Ry(pitch) Rx(roll) R0``.

        Args:
            offset: ``[x, y, z, roll, pitch, yaw]`` from the neutral pose [m, rad].

        Returns:
            ``(p, R)``, position (3,) [m] and rotation (3, 3).

        Raises:
            NonFiniteInputError: ``offset`` is not six finite numbers.
        """
        o = as_finite(offset, "offset", (6,))
        return self.neutral_position + o[:3], rpy_to_matrix(*o[3:]) @ self.neutral_rotation

    def offset_from_pose(self, p, R) -> np.ndarray:
        """The offset from neutral of a pose of {P} in {C}: the inverse of :meth:`pose_from_offset`.

        Args:
            p: Position (3,) [m].
            R: Rotation (3, 3).

        Returns:
            ``[x, y, z, roll, pitch, yaw]`` [m, rad].
        """
        return np.concatenate([np.asarray(p) - self.neutral_position,
                               matrix_to_rpy(np.asarray(R) @ self.neutral_rotation.T)])

    def carriage_pose(self, aux: float) -> tuple[np.ndarray, np.ndarray]:
        """The pose of the carriage frame {C} in {0} at an aux position.

        Args:
            aux: The aux axis's coordinate [m or rad].

        Returns:
            ``(o, R)``, origin (3,) [m] and rotation (3, 3).
        """
        M = self.carriage_placement
        if self.aux.kind == "prismatic":
            return M.translation + M.rotation @ (aux * self.aux.axis_local), M.rotation.copy()
        Ra = pin.AngleAxis(aux, self.aux.axis_local).matrix()
        return M.translation.copy(), M.rotation @ Ra

    def world_pose(self, aux: float, p, R) -> tuple[np.ndarray, np.ndarray]:
        """The pose of {P} in {0} from the aux position and the pose of {P} in {C}.

        Args:
            aux: The aux axis's coordinate [m or rad].
            p: Position of {P} in {C} (3,) [m].
            R: Rotation of {P} in {C} (3, 3).

        Returns:
            ``(p, R)`` of {P} in {0}.
        """
        o, Rc = self.carriage_pose(aux)
        return o + Rc @ p, Rc @ R


def _joint(model: pin.Model, name: str, where) -> int:
    if not model.existJointName(name):
        raise ModelError(where, f"joint {name!r}", "not in the URDF")
    return model.getJointId(name)


def _frame(model: pin.Model, name: str, where) -> pin.Frame:
    if not model.existFrame(name):
        raise ModelError(where, f"link {name!r}", "not in the URDF")
    return model.frames[model.getFrameId(name)]


def _attr(el: ET.Element, name: str, where) -> str:
    value = el.get(name)
    if value is None:
        raise ModelError(where, f"<{el.tag}> attribute {name!r}", "missing")
    return value


def _float_attr(el: ET.Element, name: str, where) -> float:
    text = _attr(el, name, where)
    try:
        return float(text)
    except ValueError:
        raise ModelError(where, f"<{el.tag}> attribute {name!r}", f"{text!r} is not a number") from None


def _check_limits(source, aux: AuxAxis, closures, lmin, lmax, vel) -> None:
    """A hand-edited URDF's limits must describe a machine that can move: lower < upper, finite,
    positive speeds and leg lengths."""
    unit = "m" if aux.kind == "prismatic" else "rad"
    if not (math.isfinite(aux.lower) and math.isfinite(aux.upper) and aux.lower < aux.upper):
        raise ModelError(source, "joint 'aux' <limit>",
                         f"lower {aux.lower:g} {unit} must be below upper {aux.upper:g} {unit}, both finite")
    if not (math.isfinite(aux.velocity) and aux.velocity > 0):
        raise ModelError(source, "joint 'aux' <limit velocity>", f"{aux.velocity:g} must be positive and finite")
    for k, el in enumerate(closures):
        where = f"leg {el.get('leg', k + 1)} ({_attr(el, 'actuator', source)!r}) <limit>"
        if not (math.isfinite(lmin[k]) and math.isfinite(lmax[k]) and 0 < lmin[k] < lmax[k]):
            raise ModelError(source, where, f"the leg's length range [{lmin[k]:g}, {lmax[k]:g}] m must be finite, "
                                            "positive and lower < upper")
        if not (math.isfinite(vel[k]) and vel[k] > 0):
            raise ModelError(source, where, f"velocity {vel[k]:g} m/s must be positive and finite")


def from_urdf_text(text: str, source="<urdf>") -> Platform:
    """Build a :class:`Platform` from URDF text (see :func:`load_platform`).

    Args:
        text: The URDF.
        source: Where it came from, for errors.

    Returns:
        The platform.

    Raises:
        ModelError: The text is not valid XML, or a joint, link, limit or the ``rss_pin_platform``
            element is missing or wrong (the file and the element named).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(source, f"line {exc.position[0]}", f"not valid XML: {exc}") from None
    ext = root.find("rss_pin_platform")
    if ext is None:
        raise ModelError(source, "<rss_pin_platform>", "missing: the loop closures are not described")
    closures = ext.findall("closure")
    if len(closures) != 6:
        raise ModelError(source, "<rss_pin_platform>/<closure>", f"found {len(closures)}, need 6")
    try:
        model = pin.buildModelFromXML(text)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError from urdfdom
        raise ModelError(source, "urdf", f"Pinocchio cannot build it: {exc}") from exc

    aux_id = _joint(model, _attr(ext, "aux_joint", source), source)
    plate_id = _joint(model, _attr(ext, "plate_joint", source), source)
    if model.joints[plate_id].shortname() != "JointModelFreeFlyer":
        raise ModelError(source, "joint 'plate_joint'", "must be of type floating")
    if model.parents[plate_id] != aux_id:
        raise ModelError(source, "joint 'plate_joint'", "must hang from the carriage")
    aux_joint = model.joints[aux_id]
    short = aux_joint.shortname()
    kind = {"JointModelPX": "prismatic", "JointModelPY": "prismatic", "JointModelPZ": "prismatic",
            "JointModelRX": "revolute", "JointModelRY": "revolute", "JointModelRZ": "revolute"}.get(short)
    if kind is None:
        raise ModelError(source, "joint 'aux'", f"must be prismatic or revolute about an axis, is {short}")
    axis_local = np.zeros(3)
    axis_local["XYZ".index(short[-1])] = 1.0
    iq, iv = aux_joint.idx_q, aux_joint.idx_v
    carriage = model.jointPlacements[aux_id]
    aux = AuxAxis(kind=kind, axis=carriage.rotation @ axis_local, axis_local=axis_local,
                  lower=float(model.lowerPositionLimit[iq]), upper=float(model.upperPositionLimit[iq]),
                  velocity=float(model.velocityLimit[iv]), q_index=iq)

    base, top, lmin, lmax, vel, off, effort = [], [], [], [], [], [], []
    urot, srot, qidx, vidx = [], [], [], []
    cmodels = pin.StdVec_RigidConstraintModel()
    for k, el in enumerate(closures):
        names = (_attr(el, "universal", source).split() + [_attr(el, "actuator", source)]
                 + _attr(el, "spherical", source).split())
        if len(names) != 6:
            raise ModelError(source, f"<closure leg={el.get('leg')!r}>",
                             "needs 2 universal, 1 actuator and 3 spherical joints")
        ids = [_joint(model, n, source) for n in names]
        expected_parent = [aux_id] + ids[:-1]
        for j, parent, n in zip(ids, expected_parent, names, strict=False):
            if model.parents[j] != parent:
                raise ModelError(source, f"joint {n!r}", "is not in the order u1 u2 p s1 s2 s3 from the carriage")
        shorts = [model.joints[j].shortname() for j in ids]
        if shorts != ["JointModelRX", "JointModelRY", "JointModelPZ", "JointModelRX", "JointModelRY", "JointModelRZ"]:
            raise ModelError(source, f"<closure leg={el.get('leg')!r}>",
                             f"joint axes must be x y z(prismatic) x y z, got {shorts}")
        for j, n in zip(ids[1:], names[1:], strict=False):
            M = model.jointPlacements[j]
            if not (np.allclose(M.rotation, np.eye(3)) and np.allclose(M.translation[:2], 0)
                    and (n == names[2] or np.allclose(M.translation, 0))):
                raise ModelError(source, f"joint {n!r}", "origin must be the identity (prismatic: along z)")
        tip = _frame(model, _attr(el, "tip", source), source)
        socket = _frame(model, _attr(el, "socket", source), source)
        if tip.parentJoint != ids[-1] or not tip.placement.isIdentity(1e-12):
            raise ModelError(source, f"link {tip.name!r}", "must sit at the origin of the last spherical joint")
        if socket.parentJoint != plate_id:
            raise ModelError(source, f"link {socket.name!r}", "must be fixed to the top plate")
        Mu = model.jointPlacements[ids[0]]
        base.append(Mu.translation.copy())
        urot.append(Mu.rotation.copy())
        top.append(socket.placement.translation.copy())
        srot.append(socket.placement.rotation.copy())
        jp = model.joints[ids[2]]
        off.append(model.jointPlacements[ids[2]].translation[2])
        lmin.append(off[-1] + model.lowerPositionLimit[jp.idx_q])
        lmax.append(off[-1] + model.upperPositionLimit[jp.idx_q])
        vel.append(model.velocityLimit[jp.idx_v])
        # (a URDF's effort of 0 is "not given")
        effort.append(model.effortLimit[jp.idx_v] if model.effortLimit[jp.idx_v] > 0 else math.inf)
        qidx.append([model.joints[j].idx_q for j in ids])
        vidx.append([model.joints[j].idx_v for j in ids])
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, model, ids[-1], tip.placement,
                                      plate_id, socket.placement, pin.ReferenceFrame.LOCAL)
        cm.name = f"leg{k + 1}_closure"
        cmodels.append(cm)

    _check_limits(source, aux, closures, np.array(lmin), np.array(lmax), np.array(vel))
    cones = {key: _float_attr(ext, key, source) for key in ("universal_cone", "spherical_cone", "plate_yaw_limit")}
    for key, value in cones.items():
        if not 0 < value <= math.pi:
            raise ModelError(source, f"<rss_pin_platform {key}>", f"{value:g} rad is not an angle in (0, pi]")
    plate = model.jointPlacements[plate_id]
    frames = {}
    for key in ("sensor_frame", "mount_frame"):
        f = _frame(model, _attr(ext, key, source), source)
        if f.parentJoint != plate_id:
            raise ModelError(source, f"link {f.name!r}", "must be fixed to the top plate")
        frames[key] = f.placement.copy()
    urot = np.array(urot)
    srot = np.array(srot)
    return Platform(
        name=_attr(ext, "name", source), source=Path(str(source)), model=model,
        constraint_models=cmodels, aux=aux, base_anchors=np.array(base), top_anchors=np.array(top),
        length_min=np.array(lmin), length_max=np.array(lmax), leg_velocity=np.array(vel),
        universal_axes=urot[:, :, 2].copy(), spherical_axes=srot[:, :, 2].copy(),
        universal_cone=cones["universal_cone"], spherical_cone=cones["spherical_cone"],
        yaw_limit=cones["plate_yaw_limit"],
        neutral_position=plate.translation.copy(), neutral_rotation=plate.rotation.copy(),
        carriage_placement=carriage.copy(), sensor_placement=frames["sensor_frame"],
        mount_placement=frames["mount_frame"], leg_q_index=np.array(qidx), leg_v_index=np.array(vidx),
        plate_q_index=model.joints[plate_id].idx_q, plate_v_index=model.joints[plate_id].idx_v,
        universal_rotations=urot, socket_rotations=srot, retracted_offset=np.array(off), urdf=text,
        leg_effort=np.array(effort),
    )


def load_platform(which="slide") -> Platform:
    """Load a platform by name or from a file.

    A name loads the committed ``urdf/NAME.urdf``; a YAML geometry is expanded through the xacro
    macro first.

    Args:
        which: ``"slide"``, ``"rotary"``, or a path to a ``.urdf`` or ``.yaml`` geometry.

    Returns:
        The platform.

    Raises:
        ModelError: The file does not exist, cannot be read, or is not a platform (the file and the
            element named).
    """
    if isinstance(which, str) and which in _urdf.PLATFORMS:
        path = _urdf.URDF_DIR / f"{which}.urdf"
    else:
        path = Path(which)
        if not path.exists():
            raise ModelError(path, "platform", "neither a file nor a platform that ships with rss_pin "
                             f"({', '.join(_urdf.PLATFORMS)})")
    if path.suffix in (".yaml", ".yml"):
        return from_urdf_text(_urdf.expand(path), source=path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelError(path, "file", exc.strerror or str(exc)) from None
    except UnicodeDecodeError as exc:
        line = path.read_bytes()[: exc.start].count(b"\n") + 1
        raise ModelError(path, f"line {line}", "not UTF-8 text: not a URDF") from None
    return from_urdf_text(text, source=path)
