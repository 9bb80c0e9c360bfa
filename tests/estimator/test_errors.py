"""Every estimator error that means "the input is wrong" is an InputError, which the CLI and the window catch once."""
import importlib
import inspect
import pkgutil

import triadcal.estimator
from triadcal.estimator.errors import InputError
from triadcal.estimator.multi.joint import SessionAborted
from triadcal.estimator.plan_optimise import PlanCancelled
from triadcal.plugins.api import SettingsError


def value_errors_defined_in_the_estimator() -> dict[str, type]:
    found = {}
    for info in pkgutil.walk_packages(triadcal.estimator.__path__, "triadcal.estimator."):
        module = importlib.import_module(info.name)
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ == module.__name__ and issubclass(cls, ValueError) and cls is not InputError:
                found[name] = cls
    return found


def test_every_value_error_of_the_estimator_is_an_input_error():
    errors = value_errors_defined_in_the_estimator()
    assert {"PlanError", "CalibrationInputError", "LevellingSourceError", "StudyInputError", "ResultFileError",
            "RunFileError", "WriteError", "UncertaintyInputError", "TimingError", "FixtureFileError",
            "SessionFileError", "TrajectoryFileError"} <= set(errors)
    assert [name for name, cls in errors.items() if not issubclass(cls, InputError)] == []


def test_a_bad_device_setting_is_an_input_error_and_a_cancel_is_none():
    assert issubclass(SettingsError, InputError)
    assert not issubclass(PlanCancelled, InputError) and not issubclass(SessionAborted, InputError)
