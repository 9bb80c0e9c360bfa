"""`triadcal apply`: corrected static dwells read 1 g along orthogonal axes."""
import json

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import gravity_in_platter
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import StaticPlan

DWELL_S, SETTLE_S = 30.0, 1.0


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """A static-12 run (30 s dwells), its calibration file and the corrected outputs."""
    rng = np.random.default_rng(11)
    config = with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(12, dwell_s=DWELL_S))
    sim = simulate(config, rng)
    try:
        from triadcal.estimator.static import calibrate_static
        result = calibrate_static(sim.run)
    except ImportError:  # the static method is not in the tree yet: the truth stands in
        result = sim.truth
    folder = tmp_path_factory.mktemp("apply")
    write_run(folder / "run.csv", sim.run)
    cal = CalibrationFile(result, CalibrationRecord("SN-7", "tester", "virtual", "2026-12-13T20:00:00Z", "0.1.0"))
    cal.save(folder / "cal.json")
    assert main(["apply", str(folder / "cal.json"), str(folder / "run.csv"), "-o", str(folder / "out.csv")]) == 0
    return sim, folder


def dwell_means(sim, corrected):
    """Mean corrected force and true up direction per dwell, skipping the settling after each move."""
    t = corrected[:, 0]
    means, ups = [], []
    plan = sim.config.trajectory
    for (start, end), (l1, l2) in zip(plan.dwell_intervals(), plan.positions_rad):
        inside = (t >= start + SETTLE_S) & (t < end)
        means.append(corrected[inside, 1:].mean(axis=0))
        ups.append(gravity_in_platter(l1, l2))
    return np.array(means), np.array(ups), int(inside.sum())


def test_output_has_the_promised_columns_and_every_sample(session):
    sim, folder = session
    lines = (folder / "out.csv").read_text().splitlines()
    assert lines[0] == "t_s,fx_g,fy_g,fz_g"
    assert len(lines) - 1 == sim.run.samples


def test_static_dwells_read_one_g_within_the_noise(session):
    sim, folder = session
    means, _, n = dwell_means(sim, np.loadtxt(folder / "out.csv", delimiter=",", skiprows=1))
    sigma_mean_g = sim.config.imperfections.noise_mg * 1e-3 / np.sqrt(n)
    norms = np.linalg.norm(means, axis=1)
    # Each dwell's mean has ~sigma_mean_g noise per axis, and the calibration as much again.
    assert np.abs(norms - 1.0).max() < 5 * np.sqrt(2) * sigma_mean_g
    # The raw outputs scaled by the nominal values miss by the module's percent-level errors.
    raw = (sim.run.outputs - 1500.0) / 174.0
    raw_means, _, _ = dwell_means(sim, np.column_stack([sim.run.t, raw]))
    assert np.abs(np.linalg.norm(raw_means, axis=1) - 1.0).max() > 20 * sigma_mean_g


def test_corrected_axes_are_orthogonal(session):
    sim, folder = session
    means, ups, n = dwell_means(sim, np.loadtxt(folder / "out.csv", delimiter=",", skiprows=1))
    # corrected = A · true up, over the 12 dwells: the rows of A are the implied sensitive axes.
    A = np.linalg.lstsq(ups, means, rcond=None)[0].T
    gram = A @ A.T
    sigma_angle = sim.config.imperfections.noise_mg * 1e-3 / np.sqrt(n)  # rad, per dwell and axis
    assert np.abs(gram - np.eye(3)).max() < 10 * sigma_angle
    # The module's own axes, drawn with 1-degree misalignments, are far from that.
    M = sim.truth.triad().M
    assert np.abs(M @ M.T - np.eye(3)).max() > 3 * 10 * sigma_angle


def run_apply(tmp_path, cal_path, run_path, capsys):
    code = main(["apply", str(cal_path), str(run_path), "-o", str(tmp_path / "o.csv")])
    return code, capsys.readouterr().err.strip()


def test_bad_files_get_one_line_that_names_them(session, tmp_path, capsys):
    sim, folder = session
    cal, run = folder / "cal.json", folder / "run.csv"
    bare = tmp_path / "result.json"
    sim.truth.save(bare)
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    counts_run = tmp_path / "counts.csv"
    counts_run.write_text(run.read_text())
    meta = json.loads((folder / "run.json").read_text())
    (tmp_path / "counts.json").write_text(json.dumps({**meta, "output_unit": "counts"}))
    cases = [
        (tmp_path / "nothing.json", run, "nothing.json: no such file"),
        (broken, run, "broken.json: not valid JSON"),
        (bare, run, "result.json is a result, not a calibration file: "),
        (cal, tmp_path / "absent.csv", "absent.csv"),
        (cal, counts_run, "counts.csv: outputs are in counts"),
    ]
    for cal_path, run_path, message in cases:
        code, err = run_apply(tmp_path, cal_path, run_path, capsys)
        assert code == 2, message
        assert message in err and "\n" not in err and "Traceback" not in err
