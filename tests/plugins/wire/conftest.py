"""Fixtures of the wire-driver tests: a rig's truth and bounded waits on real byte streams."""
import time
import uuid

import can
import numpy as np
import pytest

from triadcal.estimator.simulate import preset, with_overrides

TIME_SCALE = 20.0  # simulated seconds per second: a 10 s profile takes half a second


@pytest.fixture
def rig_config():
    return make_config


def make_config(noise_mg=0.0, rate_hz=200.0):
    return with_overrides(preset("table4-exp1", np.random.default_rng(0)), noise_mg=noise_mg, sample_rate_hz=rate_hz)


@pytest.fixture
def wait_until():
    return _wait_until


def _wait_until(predicate, timeout_s=5.0, what="the condition"):
    """Polls predicate() until it holds; the bound is on real time, the data are real bytes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"{what} did not happen within {timeout_s} s")


@pytest.fixture
def virtual_channel():
    """A fresh python-can virtual channel name: no other test's frames on it."""
    return f"triadcal-{uuid.uuid4().hex[:8]}"


@pytest.fixture
def virtual_bus(virtual_channel):
    """A factory whose every call joins the test's virtual channel."""
    return lambda: can.Bus(interface="virtual", channel=virtual_channel)


@pytest.fixture
def collect():
    return _collect


def _collect(read, predicate, timeout_s=5.0):
    """Blocks from read() (AngleBlock or OutputBlock) until predicate(t, values) holds."""
    ts, vals, lost = [], [], [0]

    def more():
        block = read()
        ts.append(block.t_s)
        vals.append(block.angles_rad if hasattr(block, "angles_rad") else block.outputs)
        lost[0] += block.lost
        t, v = np.concatenate(ts), np.vstack(vals)
        return predicate(t, v)

    _wait_until(more, timeout_s, "enough readings")
    return np.concatenate(ts), np.vstack(vals), lost[0]
