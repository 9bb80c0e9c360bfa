"""The conformance suite of a LevelInput: a reading of dpsi - dlambda2 with its sigma."""
from __future__ import annotations

import math

from triadcal.estimator.model import LevelCheck

from .conformance import Conformance


class LevelConformance(Conformance):
    """Subclass it with plugin_name, plugin, device_name and the fixture `connection`."""

    kind = "level"

    def test_it_reads_a_finite_level_check_with_a_positive_sigma(self, device):
        reading = device.read_level()
        assert isinstance(reading, LevelCheck)
        assert math.isfinite(reading.delta_psi_minus_delta_lambda2_arcmin) and reading.sigma_arcmin > 0
