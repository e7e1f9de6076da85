r"""Force/torque sensor compensation of the hardware mounted on it (Section III-A, Eqs. 9-14).

The sensor {S} is fixed in the top plate {P}; the mounted hardware is a rigid body with mass
properties known in {S} (:class:`PayloadInertia`). Its dynamic wrench is the one Pinocchio's RNEA
needs to move it -- gravity as the acceleration of {0} (Eq. 10), the plate's twist and acceleration
carried to {S} (Eqs. 11-12), Newton-Euler of the body (Eq. 13) -- and, as the sensor reads the
*reaction* (Eq. 14),

.. math:: F_{dyn} = -\mathrm{RNEA}(v_S, a_S), \qquad F_{ext} = F_S - F_{dyn} - F_{bias},

with ``F_S`` the wrench the payload exerts on the sensor, in {S}, torque about the origin of {S};
``F_ext`` the external wrench acting on the payload, at the same point and axes.

Motion inputs are Pinocchio's: the body twist ``v = [v; w]`` of {P} in {P} axes and its time
derivative ``a = dv/dt`` (the spatial acceleration; the classical acceleration of the origin is
``a_lin + w x v_lin``). Rigidly attached frames share accelerations through the same adjoint as
twists (Eq. 12), so ``v_S = X_SP v`` and ``a_S = X_SP a``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import InertiaError
from ..spatial import QUATERNION_TOLERANCE, as_finite, as_unit_quaternion, in_range

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class PayloadInertia:
    """Mass [kg], centre of mass ``com`` [m] in {S}, inertia about the centre of mass [kg m^2] in
    {S} axes. Checked for physical consistency (positive mass, positive-definite inertia obeying the
    triangle inequalities) unless ``check=False``."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    check: bool = True

    def __post_init__(self):
        object.__setattr__(self, "com", as_finite(self.com, "com", (3,)).copy())
        object.__setattr__(self, "inertia", as_finite(self.inertia, "inertia", (3, 3)).copy())
        object.__setattr__(self, "mass", in_range(self.mass, "mass", None, None))
        J = self.inertia
        if np.abs(J - J.T).max() > 1e-9 * max(np.abs(J).max(), 1e-300):
            i, j = np.unravel_index(int(np.argmax(np.abs(J - J.T))), (3, 3))
            raise InertiaError("inertia", f"not symmetric: [{i}][{j}] = {J[i, j]:.6g}, [{j}][{i}] = {J[j, i]:.6g}")
        if self.check:
            problem = consistency_problem(self.mass, self.inertia)
            if problem:
                raise InertiaError("payload", f"physically impossible: {problem}")

    @classmethod
    def from_dynamic_parameters(cls, pi, check: bool = True) -> PayloadInertia:
        """A payload from its ten dynamic parameters about the origin of {S}.

        Args:
            pi: ``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]``.
            check: Refuse a payload no body can be (see the class).

        Returns:
            The payload, its inertia moved to the centre of mass.

        Raises:
            NonFiniteInputError: ``pi`` is not ten finite numbers.
            OutOfRangeError: The mass is not positive.
            InertiaError: With ``check``, the inertia is physically impossible.
        """
        pi = as_finite(pi, "dynamic parameters", (10,))
        m = in_range(pi[0], "mass (dynamic parameters[0])", 0.0, None, open_lower=True)
        c = pi[1:4] / m
        I_o = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
        # parallel axis: I_o = I_c + m ([c]^T [c]) = I_c + m (|c|^2 1 - c c^T)
        I_c = I_o - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        return cls(m, c, I_c, check=check)

    def to_pinocchio(self) -> pin.Inertia:
        """The payload as Pinocchio's inertia.

        Returns:
            ``pin.Inertia``, expressed at the origin of {S}.
        """
        return pin.Inertia(self.mass, self.com, self.inertia)

    def dynamic_parameters(self) -> np.ndarray:
        """The ten dynamic parameters about the origin of {S}.

        Returns:
            ``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]``.
        """
        return self.to_pinocchio().toDynamicParameters()

    def to_dict(self) -> dict:
        """The payload as JSON-ready numbers.

        Returns:
            ``{"mass", "com", "inertia"}``.
        """
        return {"mass": self.mass, "com": self.com.tolist(), "inertia": self.inertia.tolist()}


def load_payload(path):
    """Load the payload and the biases from the JSON that ``rss-pin identify`` writes.

    ``mass`` (> 0) and ``com`` (3 numbers) are required; ``inertia`` is a symmetric, physically
    consistent 3x3 or ``null`` (not identified: the payload is then a point mass, with a warning);
    ``force_bias`` and ``torque_bias`` are 3 numbers each, zero when the key is left out.

    Args:
        path: The JSON file.

    Returns:
        ``(payload, force_bias, torque_bias)``.

    Raises:
        InputFileError: The file cannot be read, or a field is missing or wrong (the field and what
            it holds named).
    """
    import json
    import warnings
    from pathlib import Path

    from ..errors import InputFileError

    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8-sig"))
    except OSError as exc:
        raise InputFileError(path, None, None, f"cannot open: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputFileError(path, None, None, "not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise InputFileError(path, exc.lineno, None, f"not JSON: {exc.msg} (column {exc.colno})") from None
    if not isinstance(doc, dict):
        raise InputFileError(path, None, None,
                             f"expected a JSON object from `rss-pin identify`, got {type(doc).__name__}")

    def numbers(key, shape, default=None):
        if key not in doc:
            if default is None:
                raise InputFileError(path, None, key, "missing (a payload JSON from `rss-pin identify` has it)")
            return np.array(default, float)
        value = doc[key]
        a = np.asarray(value, dtype=object)
        flat = a.reshape(-1) if a.shape == shape else []
        if a.shape != shape or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in flat):
            want = "a number" if shape == () else f"{'x'.join(map(str, shape))} numbers"
            raise InputFileError(path, None, key, f"is {json.dumps(value)[:80]}, expected {want}")
        a = a.astype(float)
        if not np.isfinite(a).all():
            raise InputFileError(path, None, key, f"is {json.dumps(value)[:80]}: not finite")
        return a

    mass = float(numbers("mass", ()))
    if not mass > 0:
        raise InputFileError(path, None, "mass", f"is {mass:g} kg, must be positive")
    com = numbers("com", (3,))
    fb, tb = numbers("force_bias", (3,), (0, 0, 0)), numbers("torque_bias", (3,), (0, 0, 0))
    if doc.get("inertia", 0) is None:
        warnings.warn(f"{path}: inertia not identified: compensating as a point mass", stacklevel=2)
        return PayloadInertia(mass, com, np.zeros((3, 3)), check=False), fb, tb
    inertia = numbers("inertia", (3, 3))
    try:
        payload = PayloadInertia(mass, com, inertia)
    except InertiaError as exc:
        raise InputFileError(path, None, "inertia", exc.problem) from None
    return payload, fb, tb


def consistency_problem(mass: float, inertia: np.ndarray) -> str | None:
    """Why a mass and an inertia are physically impossible, if they are.

    Args:
        mass: The mass [kg].
        inertia: The (3, 3) inertia about the centre of mass [kg m^2].

    Returns:
        ``None`` if a body can have them, else the reason: a mass that is not positive, an inertia
        that is not positive definite, or principal moments that break the triangle inequality.
    """
    if not mass > 0:
        return f"mass {mass} is not positive"
    sym = 0.5 * (inertia + inertia.T)
    ev = np.linalg.eigvalsh(sym)
    if ev.min() <= 0:
        return f"inertia is not positive definite (eigenvalues {ev})"
    a, b, c = sorted(ev)
    if a + b < c * (1 - 1e-12):
        return f"principal moments {a:.4g}, {b:.4g}, {c:.4g} break the triangle inequality"
    return None


class Compensator:
    """Streaming compensation: one sample at a time through Pinocchio's RNEA.

    A one-joint Pinocchio model -- a free-flyer whose frame is {S} carrying the payload -- is built
    once; :meth:`external_wrench` then runs ``pin.rnea`` per sample.
    """

    def __init__(self, payload: PayloadInertia, sensor_placement: pin.SE3, force_bias=(0, 0, 0),
                 torque_bias=(0, 0, 0), gravity=GRAVITY):
        self.payload = payload
        self.M_PS = sensor_placement
        self.X_SP = sensor_placement.inverse().action  # motion transform {P} -> {S}
        self.bias = np.concatenate([as_finite(force_bias, "force_bias", (3,)),
                                    as_finite(torque_bias, "torque_bias", (3,))])
        model = pin.Model()
        jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "sensor")
        model.appendBodyToJoint(jid, payload.to_pinocchio(), pin.SE3.Identity())
        model.gravity = pin.Motion(np.asarray(gravity, float), np.zeros(3))
        self.model = model
        self.data = model.createData()
        self._q = pin.neutral(model)

    def dynamic_wrench(self, R_0P, v_P, a_P) -> np.ndarray:
        """The hardware's wrench on the sensor, ``F_dyn`` in {S} (Eq. 14), by Pinocchio's RNEA.

        Args:
            R_0P: The orientation of {P} in {0} (3, 3).
            v_P: The body twist of {P} (6,).
            a_P: The body acceleration of {P} (6,).

        Returns:
            ``F_dyn`` (6,) [N, N m].
        """
        R_0S = R_0P @ self.M_PS.rotation
        q = self._q
        q[3:7] = pin.Quaternion(R_0S).coeffs()
        v_S = self.X_SP @ v_P
        a_S = self.X_SP @ a_P
        return -pin.rnea(self.model, self.data, q, v_S, a_S)

    def external_wrench(self, F_S, R_0P, v_P=None, a_P=None) -> np.ndarray:
        """The external wrench ``F_ext = F_S - F_dyn - bias`` in {S}.

        Args:
            F_S: The sensor's reading (6,) [N, N m].
            R_0P: The orientation of {P} in {0} (3, 3).
            v_P: The body twist of {P} (default: at rest).
            a_P: The body acceleration of {P} (default: at rest).

        Returns:
            ``F_ext`` (6,) [N, N m].
        """
        z = np.zeros(6)
        return np.asarray(F_S, float) - self.dynamic_wrench(R_0P, z if v_P is None else v_P,
                                                             z if a_P is None else a_P) - self.bias


def body_regressor_batch(v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Vectorised ``pin.bodyRegressor``.

    With ``abar = a_lin + w x v_lin`` (classical acceleration of the origin, gravity included as
    ``-g``) and ``h = m c``, ``I_O`` the inertia about the origin:
    ``f = m abar + alpha x h + w x (w x h)``, ``tau = I_O alpha + w x I_O w + h x abar``.

    Args:
        v: ``(N, 6)`` body twists.
        a: ``(N, 6)`` body accelerations, gravity folded in (:func:`sensor_motion`).

    Returns:
        ``(N, 6, 10)`` regressors: the wrench is ``Y @ pi``.
    """
    # compiled, one sample after the other, without the GIL (rss_pin/_core/zerog.cpp)
    return _k.regressor_batch(v, a)


def sensor_motion(M_PS: pin.SE3, R_0P: np.ndarray, v_P: np.ndarray, a_P: np.ndarray, gravity=GRAVITY):
    """The body twist and acceleration of {S}, gravity folded into the acceleration as the regressor wants.

    Args:
        M_PS: The sensor's placement in {P}.
        R_0P: ``(N, 3, 3)`` orientations of {P} in {0}.
        v_P: ``(N, 6)`` body twists of {P}.
        a_P: ``(N, 6)`` body accelerations of {P}.
        gravity: Gravity in {0} [m/s^2].

    Returns:
        ``(v_S, a_S)``, each ``(N, 6)``; ``a_S``'s linear part is ``a_lin - R_0S^T g``.
    """
    X = M_PS.inverse().action
    v_S = v_P @ X.T
    a_S = a_P @ X.T
    R_0S = R_0P @ M_PS.rotation
    a_S[:, :3] -= np.einsum("nji,j->ni", R_0S, np.asarray(gravity, float))
    return v_S, a_S


def compensate_batch(payload: PayloadInertia, M_PS: pin.SE3, R_0P, v_P, a_P, F_S, bias=None,
                     gravity=GRAVITY) -> np.ndarray:
    """Vectorised ``F_ext = F_S + Y(v_S, a_S - g) pi - bias`` for ``N`` samples.

    It equals the streaming RNEA path; the tests hold them together.

    Args:
        payload: The mounted hardware's inertial parameters.
        M_PS: The sensor's placement in {P}.
        R_0P: ``(N, 3, 3)`` orientations of {P} in {0}.
        v_P: ``(N, 6)`` body twists of {P}.
        a_P: ``(N, 6)`` body accelerations of {P}.
        F_S: ``(N, 6)`` sensor readings.
        bias: The sensor's bias (6,) (default: zero).
        gravity: Gravity in {0} [m/s^2].

    Returns:
        ``F_ext`` ``(N, 6)`` in {S}.
    """
    v_S, a_S = sensor_motion(M_PS, R_0P, v_P, a_P, gravity)
    Y = body_regressor_batch(v_S, a_S)
    return F_S + Y @ payload.dynamic_parameters() - (0.0 if bias is None else np.asarray(bias, float))


class StreamingCompensator:
    """The control loop's compensation: each sample, the causal motion estimate of the newest
    pose (:class:`~rss_pin.zerog.estimation.CausalEstimator`), then :class:`Compensator`.

    ``update(p, q, F_S) -> F_ext``; ``p`` the position and ``q = [w, x, y, z]`` the orientation of
    {P} in {0}, ``F_S`` the sensor sample in {S}. Pass ``v``/``a`` to :meth:`update` to use the
    commanded motion instead (feed-forward, :func:`~rss_pin.zerog.estimation.commanded_body_motion`).
    """

    def __init__(self, payload: PayloadInertia, sensor_placement: pin.SE3, dt: float, force_bias=(0, 0, 0),
                 torque_bias=(0, 0, 0), window: float = 0.16, gravity=GRAVITY):
        from .estimation import CausalEstimator

        self.compensator = Compensator(payload, sensor_placement, force_bias, torque_bias, gravity)
        self.estimator = CausalEstimator(dt, window)
        q = pin.Quaternion(sensor_placement.rotation)
        self._q_ps = np.array([q.w, q.x, q.y, q.z])
        self._X = np.ascontiguousarray(self.compensator.X_SP)
        self._pi = np.ascontiguousarray(payload.dynamic_parameters())
        self._g = np.asarray(gravity, float).copy()

    def update(self, p, q, F_S, v=None, a=None) -> np.ndarray:
        """The external wrench in {S} for the newest sample, gravity from the measured orientation.

        A sample that is checked and refused never reaches the estimator, so one bad sample never
        poisons the samples after it.

        Args:
            p: The position of {P} in {0} (3,) [m].
            q: The orientation of {P} in {0} as a unit quaternion (4,).
            F_S: The sensor's reading (6,) [N, N m].
            v: The body twist of {P}, when known (default: estimated from the poses).
            a: The body acceleration of {P}, when known (default: estimated).

        Returns:
            ``F_ext`` (6,) [N, N m].

        Raises:
            NonFiniteInputError: An input is not finite.
            RotationError: ``q`` is not a unit quaternion.
            ShapeError: An input has the wrong shape.
        """
        from .estimation import _stream_step

        c, e = self.compensator, self.estimator
        if v is None and a is None:
            # the checks, the estimate and the compensation in one compiled call; a sample it
            # refuses (and leaves out of the window) takes the checks below, which name what is wrong
            try:
                out = _k.stream_compensate(e.buf, e.W, e.count, p, q, F_S, self._q_ps, self._X, self._pi, self._g,
                                           c.bias, QUATERNION_TOLERANCE)
            except TypeError:  # (not an array of numbers)
                out = None
            if out is not None:
                e.count += 1
                return out
        p = as_finite(p, "p", (3,))
        q = as_finite(q, "q", (4,))
        as_unit_quaternion(q, "q")  # checked, used as given (as the batch path does)
        F_S = as_finite(F_S, "F_S", (6,))
        if v is not None:
            v = as_finite(v, "v", (6,))
        if a is not None:
            a = as_finite(a, "a", (6,))
        v_S, a_S, q_S = _stream_step(e.buf, e.W, e.count, p, q, self._q_ps, self._X)
        e.count += 1
        if v is not None:
            v_S = self._X @ v
        if a is not None:
            a_S = self._X @ a
        c._q[3:7] = q_S
        return F_S + pin.rnea(c.model, c.data, c._q, v_S, a_S) - c.bias


def compensate_log(log, payload: PayloadInertia, sensor_placement: pin.SE3, force_bias=(0, 0, 0),
                   torque_bias=(0, 0, 0), offline: bool = False, gravity=GRAVITY) -> np.ndarray:
    """The external wrench for a whole log, causal or offline.

    By default each row is what the control loop would have computed then (the causal estimator
    over its past); ``offline`` uses the zero-lag estimate.

    Args:
        log: A :class:`~rss_pin.zerog.synthetic.SensorLog`.
        payload: The mounted hardware's inertial parameters.
        sensor_placement: The sensor's placement in {P}.
        force_bias: The sensor's force bias (3,) [N].
        torque_bias: The sensor's torque bias (3,) [N m].
        offline: Use the zero-lag offline motion estimate.
        gravity: Gravity in {0} [m/s^2].

    Returns:
        ``F_ext`` ``(N, 6)`` in {S} [N, N m].
    """
    from . import estimation

    est = estimation.offline if offline else estimation.causal_batch
    v, a = est(log.t, log.position, log.quaternion)
    bias = np.concatenate([np.asarray(force_bias, float), np.asarray(torque_bias, float)])
    return compensate_batch(payload, sensor_placement, log.rotations, v, a, log.wrench, bias, gravity)


class FastCompensator:
    """:class:`Compensator`'s arithmetic through one compiled call (the Newton-Euler equations of the
    one body, :func:`rss_pin._kernels.body_wrench`, which equal ``pin.rnea`` on the one-body model;
    the tests hold them together to 1e-9): about 3 us a sample instead of 17, for the simulator loop
    that compensates two sensors and emulates two more every tick."""

    def __init__(self, payload: PayloadInertia, sensor_placement: pin.SE3, force_bias=(0, 0, 0),
                 torque_bias=(0, 0, 0), gravity=GRAVITY):
        self.payload = payload
        self.pi = np.ascontiguousarray(payload.dynamic_parameters())
        self.R_PS = np.ascontiguousarray(sensor_placement.rotation)
        self.X_SP = np.ascontiguousarray(sensor_placement.inverse().action)
        self.bias = np.concatenate([as_finite(force_bias, "force_bias", (3,)),
                                    as_finite(torque_bias, "torque_bias", (3,))])
        self.g = np.asarray(gravity, float).copy()

    def dynamic_wrench(self, R_0P, v_P, a_P) -> np.ndarray:
        """The hardware's wrench on the sensor, ``F_dyn`` in {S} (Eq. 14), compiled.

        Args:
            R_0P: The orientation of {P} in {0} (3, 3).
            v_P: The body twist of {P} (6,).
            a_P: The body acceleration of {P} (6,).

        Returns:
            ``F_dyn`` (6,): minus the wrench that moves the body.
        """
        from .._kernels import body_wrench

        return -body_wrench(self.pi, R_0P @ self.R_PS, self.X_SP @ v_P, self.X_SP @ a_P, self.g)

    def external_wrench(self, F_S, R_0P, v_P, a_P) -> np.ndarray:
        """The external wrench ``F_ext = F_S - F_dyn - bias`` in {S}.

        Args:
            F_S: The sensor's reading (6,) [N, N m].
            R_0P: The orientation of {P} in {0} (3, 3).
            v_P: The body twist of {P} (6,).
            a_P: The body acceleration of {P} (6,).

        Returns:
            ``F_ext`` (6,) [N, N m].
        """
        return np.asarray(F_S, float) - self.dynamic_wrench(R_0P, v_P, a_P) - self.bias
