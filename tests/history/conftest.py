"""Fixtures of the history tests: a module's yearly calibration files. The backends'
fixtures (history_db, postgres_url, postgres_server) are in tests/conftest.py."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import MISALIGNMENT_NAMES
from triadcal.estimator.results import CalibrationResult, ParameterSet, parameter_set_from_model
from triadcal.estimator.simulate import random_triad


class DriftingModule:
    """A module whose x bias rises by W0_STEP_MV between calibrations."""

    W0_STEP_MV = 0.35
    SIGMA = ParameterSet(K_mV_per_g=(0.01,) * 3, W0_mV=(0.1,) * 3,
                         misalignment_arcmin={n: 0.5 for n in MISALIGNMENT_NAMES})

    def __init__(self):
        self.triad = random_triad(np.random.default_rng(7))

    def calibration(self, k: int, serial="SN-1", method="static", date_utc: str | None = None) -> CalibrationFile:
        """The k-th calibration: yearly from 2020 for small k, else by the minute in 2030 (k < 1440)."""
        triad = replace(self.triad, W0=self.triad.W0 + np.array([k * self.W0_STEP_MV, 0, 0]))
        result = CalibrationResult(method, parameter_set_from_model(triad, with_nonlinearity=False), self.SIGMA,
                                   100.0, 10)
        date = date_utc or (f"{2020 + k}-06-01T12:00:00Z" if k < 30 else f"2030-06-01T{k // 60:02d}:{k % 60:02d}:00Z")
        return CalibrationFile(result, CalibrationRecord(serial, "op", "SDA-15", date, "0.1.0"))


@pytest.fixture(scope="session")
def module():
    return DriftingModule()
