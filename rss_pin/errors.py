"""Exceptions of rss_pin, rooted in :class:`RssPinError`.

Each exception carries the data that explains it (which leg, which value, which limit), so a
caller can act on it without parsing the message.
"""

from __future__ import annotations


def _plain(value):
    """A NumPy scalar as the Python number it holds, so that messages read ``0.5``, not
    ``np.float64(0.5)``; anything else as it is."""
    item = getattr(value, "item", None)
    return item() if callable(item) and getattr(value, "shape", None) == () else value


class RssPinError(Exception):
    """Base class of every error raised by rss_pin.

    Subclasses keep their constructor arguments in ``_init_args`` so that they pickle (and so
    cross process boundaries, e.g. from ``rss-pin compare``'s workers) intact.
    """

    _init_args: tuple = ()

    def __reduce__(self):  # (an error with one message, like IdentificationError, keeps it)
        return (type(self), self._init_args or self.args)


class ModelError(RssPinError):
    """A geometry (YAML), xacro or URDF description is malformed.

    Attributes:
        path: File that holds the problem.
        element: Key (YAML) or element/attribute (URDF) at fault.
    """

    def __init__(self, path, element: str, message: str):
        self._init_args = (path, element, message)
        self.path = str(path)
        self.element = element
        super().__init__(f"{self.path}: {element}: {message}")


class NonFiniteInputError(RssPinError, ValueError):
    """An input holds NaN or an infinity.

    Attributes:
        field: Name of the argument.
        index: Flat index of the first non-finite entry.
    """

    def __init__(self, field: str, index: int, value: float):
        self._init_args = (field, index, value)
        self.field = field
        self.index = index
        self.value = value
        super().__init__(f"{field}[{index}] is {_plain(value)!r}: inputs must be finite")


class ShapeError(RssPinError, ValueError):
    """An array argument has the wrong shape."""

    def __init__(self, field: str, shape, expected: str):
        self._init_args = (field, shape, expected)
        self.field = field
        self.shape = tuple(shape)
        super().__init__(f"{field} has shape {self.shape}, expected {expected}")


class UnreachablePoseError(RssPinError, ValueError):
    """A pose puts a leg outside its stroke or a joint outside its cone.

    Attributes:
        joint: What is violated, e.g. ``"leg 3 length"`` or ``"leg 3 spherical cone"``.
        value: The value reached [m or rad].
        lower: Lower limit [m or rad] (``None`` for a cone, whose lower limit is 0).
        upper: Upper limit [m or rad].
        excess: By how much the limit is passed [m or rad], always positive.
    """

    def __init__(self, joint: str, value: float, lower: float | None, upper: float, unit: str):
        self._init_args = (joint, value, lower, upper, unit)
        self.joint = joint
        self.value = float(value)
        self.lower = lower
        self.upper = float(upper)
        if lower is not None and value < lower:
            self.excess = float(lower - value)
            where = f"below its minimum {lower:.6g} {unit}"
        else:
            self.excess = float(value - upper)
            where = f"above its maximum {upper:.6g} {unit}"
        super().__init__(
            f"{joint} is {value:.6g} {unit}, {where} by {self.excess:.3g} {unit}"
        )


class ConvergenceError(RssPinError, RuntimeError):
    """An iterative solver did not converge.

    Attributes:
        iterations: Iterations spent.
        residual: Last residual norm.
    """

    def __init__(self, what: str, iterations: int, residual: float, hint: str = ""):
        self._init_args = (what, iterations, residual, hint)
        self.iterations = iterations
        self.residual = float(residual)
        msg = f"{what} did not converge in {iterations} iterations (residual {residual:.3g})"
        super().__init__(msg + (f": {hint}" if hint else ""))


class InputFileError(RssPinError, ValueError):
    """A CSV or log file is malformed.

    Attributes:
        path: The file.
        line: 1-based line number in the file (the header is line 1), or ``None``.
        column: Column name, or ``None``.
    """

    def __init__(self, path, line: int | None, column: str | None, message: str):
        self._init_args = (path, line, column, message)
        self.path = str(path)
        self.line = line
        self.column = column
        where = self.path
        if line is not None:
            where += f", line {line}"
        if column is not None:
            where += f", column {column!r}"
        super().__init__(f"{where}: {message}")


class ConfigError(RssPinError, ValueError):
    """A configuration (lab layout, docking run) has a bad key or value.

    Attributes:
        path: The file (or ``"<config>"`` for a mapping given in Python).
        key: Dotted key at fault, e.g. ``"contact.stiffness"``.
        value: The value found (``None`` for a missing key).
        message: What is wrong with it.
    """

    def __init__(self, path, key: str, value, message: str):
        self._init_args = (path, key, value, message)
        self.path = str(path)
        self.key = key
        self.value = value
        self.message = message
        got = "" if value is None else f" (got {_plain(value)!r})"
        super().__init__(f"{self.path}: {key}: {message}{got}")


class RotationError(RssPinError, ValueError):
    """A rotation matrix that is not orthonormal with determinant +1, or a quaternion that is not
    of unit norm.

    Attributes:
        field: Name of the argument.
        deviation: ``max |R^T R - I|`` (or ``| |q| - 1 |``), or ``inf`` for a reflection.
        tolerance: The largest deviation accepted.
    """

    def __init__(self, field: str, deviation: float, tolerance: float, what: str = "rotation matrix"):
        self._init_args = (field, deviation, tolerance, what)
        self.field = field
        self.deviation = float(deviation)
        self.tolerance = float(tolerance)
        super().__init__(f"{field} is not a {what}: deviation {self.deviation:.3g}, tolerance {self.tolerance:.3g}")


class SingularPoseError(RssPinError, ValueError):
    """The platform's Jacobian is singular (or numerically so) at the pose asked for.

    Attributes:
        condition: The inverse Jacobian's condition number there (``inf`` if exactly singular).
    """

    def __init__(self, condition: float):
        self._init_args = (condition,)
        self.condition = float(condition)
        super().__init__(f"the pose is singular (condition number {self.condition:.3g}): no Jacobian there")


class OutOfRangeError(RssPinError, ValueError):
    """A numeric argument outside the range it must lie in.

    Attributes:
        field: Name of the argument.
        value: The value given.
        lower, upper: The range (``None``: unbounded on that side); ``open_lower`` whether
            ``lower`` itself is excluded.
    """

    def __init__(self, field: str, value, lower=None, upper=None, open_lower: bool = False):
        self._init_args = (field, value, lower, upper, open_lower)
        self.field, self.value, self.lower, self.upper = field, value, lower, upper
        lo = "-inf" if lower is None else f"{lower:g}"
        hi = "inf" if upper is None else f"{upper:g}"
        span = f"{'(' if open_lower or lower is None else '['}{lo}, {hi}{')' if upper is None else ']'}"
        super().__init__(f"{field} is {_plain(value)!r}, outside {span}")


class OutputFileError(RssPinError, OSError):
    """A file cannot be written (a directory, no permission, no such folder).

    Attributes:
        path: The file.
    """

    def __init__(self, path, message: str):
        self._init_args = (path, message)
        self.path = str(path)
        super().__init__(f"{self.path}: {message}")


class ChoiceError(RssPinError, ValueError):
    """A name that is not one of the choices (a method, a scenario, a compensation).

    Attributes:
        field: What was being chosen.
        value: The name given.
        choices: The names accepted.
    """

    def __init__(self, field: str, value, choices):
        self._init_args = (field, value, tuple(choices))
        self.field, self.value, self.choices = field, value, tuple(choices)
        super().__init__(f"unknown {field} {_plain(value)!r}; choose one of {', '.join(map(str, self.choices))}")


class InertiaError(RssPinError, ValueError):
    """A mass matrix or inertia that no body has: not symmetric, not positive definite, or breaking
    the triangle inequality of its principal moments.

    Attributes:
        field: Name of the argument.
        problem: What is wrong, with the numbers.
    """

    def __init__(self, field: str, problem: str):
        self._init_args = (field, problem)
        self.field, self.problem = field, problem
        super().__init__(f"{field}: {problem}")


class ProtocolError(RssPinError, ValueError):
    """A datagram that does not follow its protocol (size, header, CRC, magic, version), or a
    value that does not fit its field.

    Attributes:
        what: The message kind, e.g. ``"drive feedback"``.
        problem: What is wrong, with the numbers.
    """

    def __init__(self, what: str, problem: str):
        self._init_args = (what, problem)
        self.what, self.problem = what, problem
        super().__init__(f"{what}: {problem}")


class LabFault(RssPinError, RuntimeError):
    """The lab runtime could not start or went on holding: a sensor or drive that never answered,
    a hold that was not cleared.

    Attributes:
        reason: What happened, as logged.
    """

    def __init__(self, reason: str):
        self._init_args = (reason,)
        self.reason = reason
        super().__init__(reason)


class PreparationError(RssPinError, RuntimeError):
    """What the loop measures before a run found no model of the lab: the probe's response fit
    explains too little of an axis' motion, or the calibration touch found no contact (or too
    little of one) within its bounds. The docking does not start on it.

    Attributes:
        phase: ``"response"`` or ``"calibration"``.
        reason: What was found, naming the axis, the figure and its limit.
    """

    def __init__(self, phase: str, reason: str):
        self._init_args = (phase, reason)
        self.phase = phase
        self.reason = reason
        super().__init__(f"{phase}: {reason}")
