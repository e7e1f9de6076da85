"""rss_pin: control toolkit for the Robotic Space Simulator (RSS).

Public entry points::

    from rss_pin import load_platform, leg_lengths, ForwardKinematics, aux_interval
    from rss_pin import Controller, run                       # allocation (rss_pin.solvers)
    from rss_pin import identify_log, compensate_log, StreamingCompensator   # zero-g
    from rss_pin import dock, Docking                          # the simulator loop

Conventions: SI units, radians; twists and wrenches ordered ``[linear; angular]``; poses of the
top plate {P} given in the carriage frame {C}. See the documentation's Concepts page for the frames.
"""

from importlib import metadata as _metadata

from .allocation.controller import Controller, TickResult
from .allocation.sim import RunLog, run
from .errors import (
    ChoiceError,
    ConfigError,
    ConvergenceError,
    InertiaError,
    InputFileError,
    LabFault,
    ModelError,
    NonFiniteInputError,
    OutOfRangeError,
    OutputFileError,
    PreparationError,
    ProtocolError,
    RotationError,
    RssPinError,
    ShapeError,
    SingularPoseError,
    UnreachablePoseError,
)
from .platform.kinematics import (
    ForwardKinematics,
    check_pose,
    closed_configuration,
    condition_number,
    forward_kinematics,
    inverse_jacobian,
    jacobian,
    leg_lengths,
    leg_lengths_batch,
    loop_closure_residual,
    payload_jacobian,
    reachable_batch,
)
from .platform.kinematics import (
    inverse_jacobian_pinocchio as inverse_jacobian_pinocchio,  # (kept importable, out of __all__)
)
from .platform.model import AuxAxis, Platform, load_platform
from .platform.workspace import (
    Interval,
    aux_interval,
    spherical_interval,
    workspace_map,
    x_interval,
    yaw_interval,
)
from .platform.workspace import eq5_interval as eq5_interval  # (deprecated: spherical_interval)
from .zerog.identification import (
    IdentifiabilityWarning,
    Identification,
    IdentificationError,
    identify,
    identify_log,
)
from .zerog.payload import Compensator as Compensator  # (the tests' reference, out of __all__)
from .zerog.payload import PayloadInertia, StreamingCompensator, compensate_log

__all__ = [
    "Controller", "Docking", "IdentifiabilityWarning", "Identification", "PayloadInertia", "RunLog",
    "StreamingCompensator", "TickResult", "compensate_log", "identify", "identify_log", "run",
    "AuxAxis", "ChoiceError", "ConfigError", "ConvergenceError", "ForwardKinematics", "IdentificationError",
    "InertiaError", "InputFileError", "Interval", "LabFault", "ModelError", "NonFiniteInputError",
    "OutOfRangeError", "OutputFileError", "Platform", "PreparationError", "ProtocolError", "RotationError",
    "RssPinError", "ShapeError", "SingularPoseError", "UnreachablePoseError",
    "aux_interval", "check_pose", "closed_configuration", "condition_number", "dock",
    "forward_kinematics", "inverse_jacobian", "jacobian",
    "leg_lengths", "leg_lengths_batch", "load_platform", "loop_closure_residual",
    "payload_jacobian", "reachable_batch", "spherical_interval", "workspace_map", "x_interval", "yaw_interval",
]
# (Compensator, inverse_jacobian_pinocchio and eq5_interval stay importable: the first two are the
# tests' reference answers, the last the old name of spherical_interval, left out of __all__)


def __getattr__(name: str):
    """``dock`` and ``Docking`` from the simulator loop, imported when first asked for (the loop
    brings the whole simulator, which the platforms' and allocation's users need not load)."""
    if name in ("dock", "Docking"):
        from .simulator import loop

        return getattr(loop, name)
    raise AttributeError(f"module 'rss_pin' has no attribute {name!r}")
try:
    __version__ = _metadata.version("rss_pin")  # one source: pyproject.toml
except _metadata.PackageNotFoundError:  # pragma: no cover - imported from a tree that is not installed
    __version__ = "0+unknown"
