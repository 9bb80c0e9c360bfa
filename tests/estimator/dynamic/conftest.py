"""Shared helpers of the dynamic-method tests: simulated runs with known truth."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.simulate import preset, simulate, with_overrides


def _simulated_run(name="table4-exp1", seed=0, oscillation_s=None, still_s=None, **overrides):
    """A simulated run of a preset; a shorter oscillation where the physics allows it."""
    rng = np.random.default_rng(seed)
    config = preset(name, rng)
    law = config.trajectory
    config = replace(config, trajectory=replace(
        law, oscillation_s=law.oscillation_s if oscillation_s is None else oscillation_s,
        still_s=law.still_s if still_s is None else still_s))
    return simulate(with_overrides(config, **overrides), rng)


def _normalised_errors(result, truth) -> dict[str, float]:
    """(estimate - truth) / reported sigma for every parameter the result reports."""
    values, sigma, true = result.flat(), result.flat_sigma(), truth.flat()
    return {k: (values[k] - true[k]) / sigma[k] for k in values if values[k] is not None and k in true}


@pytest.fixture
def simulated_run():
    return _simulated_run


@pytest.fixture
def normalised_errors():
    return _normalised_errors
