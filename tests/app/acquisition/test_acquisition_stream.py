"""Acquisition: interpolation against the motion itself, pairing, gaps."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.app.acquisition.interpolate import AngleTrack, interpolate_angles
from triadcal.app.acquisition.stream import AcquisitionStream
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import AngleBlock, OutputBlock

LAW = HarmonicLaw()  # 75 deg/s peak rate


def test_linear_interpolation_error_at_75_deg_s_is_within_h2_acc_over_8():
    h = 0.01  # 100 Hz telemetry
    t_readings = np.arange(0.0, LAW.duration_s, h)
    t = np.arange(0.0005, LAW.duration_s - h, 0.001)
    readings = LAW.evaluate(t_readings).angle
    error = interpolate_angles(t_readings, readings, t) - LAW.evaluate(t).angle
    peak_acc = np.abs(LAW.evaluate(t).acc).max(axis=0)
    bound = h**2 / 8 * peak_acc
    assert np.all(np.abs(error).max(axis=0) <= bound * 1.01)
    assert np.all(np.abs(error).max(axis=0) > 0.5 * bound)  # the bound is the real size, not a loose cap
    assert np.degrees(np.abs(error).max()) * 3600 < 1.2  # arcsec: far below the 2 arcmin angle-sensor budget


def test_readings_reported_modulo_360_are_unwrapped():
    t = np.arange(0.0, 40.0, 0.01)
    truth = LAW.evaluate(t).angle  # lambda1 swings through +-360 deg
    wrapped = (truth + np.pi) % (2 * np.pi) - np.pi
    track = AngleTrack()
    for part in np.array_split(np.arange(len(t)), 7):  # in blocks, as they arrive
        track.push(t[part], wrapped[part])
    t_mid = t[:-1] + 0.005
    np.testing.assert_allclose(track.at(t_mid), LAW.evaluate(t_mid).angle, atol=1e-4)


def test_a_reading_stepping_back_in_time_is_rejected():
    track = AngleTrack()
    track.push(np.array([0.0, 0.1, 0.05, 0.2]), np.zeros((4, 2)))
    assert track.rejected == 1 and list(track.t) == [0.0, 0.1, 0.2]


def blocks(t0=100.0, rate_w=1000.0, rate_a=100.0, duration=2.0):
    tw = t0 + np.arange(1, int(duration * rate_w) + 1) / rate_w
    ta = t0 + np.arange(0, int(duration * rate_a) + 1) / rate_a
    w = np.column_stack([tw, 2 * tw, 3 * tw])
    return tw, w, ta, LAW.evaluate(ta - t0).angle


def test_samples_wait_for_bracketing_readings_and_come_out_in_run_time():
    tw, w, ta, a = blocks()
    stream = AcquisitionStream(100.0)
    got = []
    stream.subscribe(got.append)
    assert stream.feed_outputs(OutputBlock(tw[:500], w[:500])) == []  # no reading yet
    stream.feed_angles(AngleBlock(ta[:21], a[:21]))  # readings up to t = 0.2 s
    assert got[0].t_s[-1] == pytest.approx(0.2) and len(got[0]) == 200
    stream.feed_angles(AngleBlock(ta[21:], a[21:]))
    stream.feed_outputs(OutputBlock(tw[500:], w[500:], lost=3))
    totals = stream.finish()
    t = np.concatenate([c.t_s for c in got])
    np.testing.assert_allclose(t, tw - 100.0)
    angles = np.vstack([c.angles_rad for c in got])
    np.testing.assert_allclose(angles, LAW.evaluate(t).angle, atol=1e-9)  # still: exact
    assert sum(c.lost_outputs for c in got) == 3 == totals.lost_outputs
    assert totals.samples == len(tw) and totals.unpaired == 0


def test_samples_outside_the_readings_or_after_the_end_are_unpaired():
    tw, w, ta, a = blocks()
    stream = AcquisitionStream(100.0, end_s=1.5)
    stream.feed_angles(AngleBlock(ta[10:], a[10:], lost=2))  # readings from t = 0.1 s
    chunks = stream.feed_outputs(OutputBlock(tw, w))
    totals = stream.finish()
    assert chunks[0].t_s[0] == pytest.approx(0.1) and chunks[0].t_s[-1] == pytest.approx(1.5)
    assert totals.unpaired == 99 + 500 and totals.lost_angles == 2
    assert sum(len(c) for c in chunks) == totals.samples and stream.last_t_s == pytest.approx(1.5)

