"""The plots' peak decimation: every peak kept."""
import numpy as np

from triadcal.app.gui.plots import peak_decimate


def test_peak_decimation_keeps_every_peak():
    t = np.arange(60_000) / 1000.0
    y = np.zeros_like(t)
    y[12_345], y[54_321] = 5.0, -7.0  # single-sample spikes
    data = peak_decimate(np.column_stack([t, y]), 1000)
    assert len(data) == 2000 and data[:, 1].max() == 5.0 and data[:, 1].min() == -7.0
    assert np.all(np.diff(data[:, 0]) >= 0)
    small = np.column_stack([t[:3000], y[:3000]])
    assert peak_decimate(small, 1000) is small  # fewer than four samples per pixel: as is
