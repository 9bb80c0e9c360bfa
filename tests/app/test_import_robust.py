"""`triadcal import --unit counts` without a datasheet takes the nominal from the still periods,
robust to a stray cell, and refuses cells no triad reads and a nominal no sensor has, naming the
row; nothing is written then."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.runfile import read_run

K_COUNTS, W0_COUNTS = 4096.0, 32768.0
UPS = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1), (1, 1, 0), (0, 1, 1)]


def positions_in_counts(still=100, move=20, seed=3):
    """Eight still positions (each axis at +-1 g) joined by moves, in counts with 2 counts of noise."""
    rows = []
    for a, b in zip(UPS, UPS[1:] + UPS[:1]):
        a, b = np.array(a, float) / np.linalg.norm(a), np.array(b, float) / np.linalg.norm(b)
        rows += [a] * still
        path = a[None, :] + np.linspace(0, 1, move)[:, None] * (b - a)[None, :]
        rows += list(path / np.linalg.norm(path, axis=1, keepdims=True))
    f = np.array(rows)
    return W0_COUNTS + K_COUNTS * f + np.random.default_rng(seed).normal(0, 2.0, f.shape)


def imported(tmp_path, counts, *options):
    t = np.arange(len(counts)) / 50.0
    np.savetxt(tmp_path / "rec.txt", np.column_stack([t, counts]), fmt="%.6g")
    return main(["import", str(tmp_path / "rec.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "counts",
                 *options, "-o", str(tmp_path / "run.csv")])


def test_a_stray_cell_does_not_move_the_nominal_taken_from_the_data(tmp_path, capsys):
    counts = positions_in_counts()
    counts[205, 1] = W0_COUNTS + 50 * K_COUNTS  # one stray sample at 50 g, within the plausible range of cells
    assert imported(tmp_path, counts) == 0
    meta = read_run(tmp_path / "run.csv").meta
    assert meta.K_nominal_mV_per_g == pytest.approx((K_COUNTS,) * 3, rel=1e-3)
    assert meta.W0_nominal_mV == pytest.approx((W0_COUNTS,) * 3, abs=0.01 * K_COUNTS)
    assert "of each output's still levels" in capsys.readouterr().out


def test_a_1e300_cell_is_refused_naming_its_row(tmp_path, capsys):
    counts = positions_in_counts()
    counts[311, 2] = 1e300
    assert imported(tmp_path, counts) == 2
    err = capsys.readouterr().err.strip()
    assert "rec.txt: data row 312, column wz: 1e+300 counts is beyond 4294967296" in err
    assert len(err.splitlines()) == 1 and not (tmp_path / "run.csv").exists()


def test_a_cell_absurd_at_the_scale_taken_from_the_data_is_refused_naming_its_rows(tmp_path, capsys):
    counts = positions_in_counts()
    counts[40, 0] = 2.0**31  # a count an ADC could give, but 5e5 g at this module's scale
    assert imported(tmp_path, counts) == 2
    err = capsys.readouterr().err.strip()
    assert "rec.txt: data rows 33-48: a value more than 100 g from the zero" in err
    assert len(err.splitlines()) == 1 and not (tmp_path / "run.csv").exists()


def test_with_a_nominal_given_an_absurd_cell_is_refused_naming_its_row(tmp_path, capsys):
    counts = positions_in_counts()
    counts[7, 0] = -1e12
    assert imported(tmp_path, counts, "--K-nominal", "4096", "--W0-nominal", "32768") == 2
    err = capsys.readouterr().err.strip()
    assert "rec.txt: data row 8, column wx: -1e+12 counts is beyond 100 g from the nominal zero" in err
    assert not (tmp_path / "run.csv").exists()


def test_an_axis_at_one_level_in_every_still_period_has_no_scale_from_the_data(tmp_path, capsys):
    counts = positions_in_counts()
    counts[:, 2] = W0_COUNTS + np.random.default_rng(1).normal(0, 2.0, len(counts))
    assert imported(tmp_path, counts) == 2
    err = capsys.readouterr().err.strip()
    assert "rec.txt: --unit counts without --K-nominal/--W0-nominal: wz did not turn through +-1 g" in err
    assert "--K-nominal" in err and len(err.splitlines()) == 1
