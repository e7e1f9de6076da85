"""The exception tree: every error pickles with its data (it crosses process boundaries in
``rss-pin compare``'s workers) and its message reads plain numbers, never NumPy reprs."""

import inspect
import pickle

import numpy as np
import pytest

from rss_pin import errors

ARGS = {
    errors.ModelError: ("a.urdf", "joint 'aux'", "bad"),
    errors.NonFiniteInputError: ("p", 1, np.float64(np.nan)),
    errors.ShapeError: ("p", (2,), "(3,)"),
    errors.UnreachablePoseError: ("leg 1 length", np.float64(3.6), 2.0, 3.45, "m"),
    errors.ConvergenceError: ("forward kinematics", 30, 1e-3, "hint"),
    errors.InputFileError: ("log.csv", 3, "fx", "'abc' is not a number"),
    errors.ConfigError: ("c.yaml", "rate", np.float64(0.0), "must be positive"),
    errors.RotationError: ("R", 0.5, 1e-6),
    errors.SingularPoseError: (np.inf,),
    errors.OutOfRangeError: ("dt", np.float64(-1.0), 0.0, 1.0),
    errors.OutputFileError: ("/x/y.csv", "is a directory"),
    errors.ChoiceError: ("strategy", np.str_("best"), ("workspace", "joint-cost")),
    errors.InertiaError: ("inertia", "not symmetric"),
    errors.ProtocolError: ("drive feedback", "51 bytes, expected 52"),
    errors.LabFault: ("the slide drives at 127.0.0.1:50152 did not answer within 2 s",),
    errors.PreparationError: ("calibration", "no contact found within 10 mm past the nominal contact"),
}


def test_every_error_class_is_covered():
    classes = {c for _, c in inspect.getmembers(errors, inspect.isclass)
               if issubclass(c, errors.RssPinError) and c is not errors.RssPinError}
    assert classes == set(ARGS)


@pytest.mark.parametrize("cls", list(ARGS), ids=lambda c: c.__name__)
def test_errors_pickle_with_their_data_and_read_plain_numbers(cls):
    exc = cls(*ARGS[cls])
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is cls and str(back) == str(exc) and repr(vars(back)) == repr(vars(exc))  # (nan != nan)
    assert "np." not in str(exc) and "array(" not in str(exc)
    assert isinstance(exc, errors.RssPinError)


def test_numeric_errors_name_the_value():
    assert str(errors.OutOfRangeError("dt", np.float64(-1.0), 0.0, 1.0)) == "dt is -1.0, outside [0, 1]"
    assert "(got 0.0)" in str(errors.ConfigError("c.yaml", "rate", np.float64(0.0), "must be positive"))


def test_an_error_with_only_a_message_keeps_it_through_pickle():
    from rss_pin.zerog.identification import IdentificationError

    exc = IdentificationError("Eq. 16 gives a mass of -86 kg")
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is IdentificationError and str(back) == str(exc)
