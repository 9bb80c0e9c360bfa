"""Fixtures of the wire-driver tests: a rig's truth, and the conformance kit's CAN channel and
bounded waits on real byte streams."""
import numpy as np
import pytest

from triadcal.estimator.simulate import preset, with_overrides
from triadcal.plugins.testing import harness
from triadcal.plugins.testing.links import can_bus, can_channel, pty_link, tcp_link  # noqa: F401 - fixtures


@pytest.fixture
def rig_config():
    return make_config


def make_config(noise_mg=0.0, rate_hz=200.0):
    return with_overrides(preset("table4-exp1", np.random.default_rng(0)), noise_mg=noise_mg, sample_rate_hz=rate_hz)


@pytest.fixture
def wait_until():
    return harness.wait_until


@pytest.fixture
def collect():
    return harness.collect
