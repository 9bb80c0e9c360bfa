"""The optional temp_C column of the run format and the simulator's warming module (issue 26):
a run carries the module's temperature where it reports one, and the simulated bias moves by
slope x (T - temp_start_C)."""
import hashlib

import numpy as np
import pytest

from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_run, read_run_blocks, write_run
from triadcal.estimator.simulate import PRESETS, preset, simulate, simulate_to_file, with_overrides
from triadcal.estimator.trajectory import StaticPlan


def _run(temp: np.ndarray | None, angles: bool = True) -> RunData:
    n = 5
    t = np.arange(n) * 0.01
    readings = np.radians(np.column_stack([np.linspace(0, 90, n), np.zeros(n)])) if angles else None
    outputs = 1500.0 + np.arange(3 * n, dtype=float).reshape(n, 3)
    return RunData(t, readings, outputs, RunMeta(), temp)


@pytest.mark.parametrize("angles", [True, False])
def test_the_temperature_column_round_trips_and_leaves_the_sidecar_as_it_was(tmp_path, angles):
    temp = np.array([25.0, 25.0625, 25.125, 25.1875, 25.25])
    write_run(tmp_path / "with.csv", _run(temp, angles))
    write_run(tmp_path / "without.csv", _run(None, angles))
    back = read_run(tmp_path / "with.csv")
    assert (tmp_path / "with.csv").read_text().splitlines()[0].endswith(",wz_mV,temp_C")
    np.testing.assert_array_equal(back.temp_C, temp)
    np.testing.assert_array_equal(back.outputs, _run(None).outputs)
    assert back.slice(1, 3).temp_C.tolist() == [25.0625, 25.125]
    assert (tmp_path / "with.json").read_text() == (tmp_path / "without.json").read_text()
    assert read_run(tmp_path / "without.csv").temp_C is None
    assert (tmp_path / "without.csv").read_text().splitlines()[0] == "t_s,lambda1_deg,lambda2_deg,wx_mV,wy_mV,wz_mV"


def test_the_column_is_read_in_blocks_and_in_any_column_order(tmp_path):
    write_run(tmp_path / "run.csv", _run(np.linspace(20.0, 21.0, 5)))
    lines = (tmp_path / "run.csv").read_text().splitlines()
    reordered = [",".join([cells[-1], *cells[:-1]]) for cells in (line.split(",") for line in lines)]
    (tmp_path / "run.csv").write_text("\n".join(reordered) + "\n")
    _, blocks = read_run_blocks(tmp_path / "run.csv", block_rows=2)
    assert np.concatenate([b.temp_C for b in blocks]).tolist() == pytest.approx(np.linspace(20.0, 21.0, 5).tolist())


def test_an_empty_temperature_cell_is_one_line_naming_the_row(tmp_path):
    write_run(tmp_path / "run.csv", _run(np.full(5, 25.0)))
    lines = (tmp_path / "run.csv").read_text().splitlines()
    lines[3] = lines[3].rsplit(",", 1)[0] + ","
    (tmp_path / "run.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFileError, match=r"run.csv: row 4, column temp_C: empty; fill it in every row"):
        read_run(tmp_path / "run.csv")


# Each preset's samples for seed 7 (t, angles, outputs) before the temperature was added.
PRESET_DIGESTS = {"random-dynamic": "aa93ae55deea5462", "static-12": "fcc8c78bb17ce2f3",
                  "table4-exp1": "19d13c1a94ec0858", "table4-exp1-offsets": "011a101762172a15",
                  "table4-exp2": "68269c11efeefa05", "table5-like": "08a2c9d4b026bed7"}


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_the_presets_make_the_same_samples_to_the_bit(name):
    rng = np.random.default_rng(7)
    run = simulate(preset(name, rng), rng).run
    digest = hashlib.sha256()
    for array in (run.t, run.angles_rad, run.outputs):
        digest.update(np.ascontiguousarray(array).tobytes())
    assert digest.hexdigest()[:16] == PRESET_DIGESTS[name]
    assert run.temp_C is None


def _warming(slope: tuple[float, float, float]):
    rng = np.random.default_rng(3)
    config = with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(6, dwell_s=60.0),
                            sample_rate_hz=50.0, warming_C_per_h=60.0, bias_thermal_slope_per_C=slope)
    return simulate(config, rng)


def test_a_warming_module_reports_its_temperature_and_its_bias_follows_it():
    slope = (0.8, -0.5, 0.3)  # mV per deg C
    warm, flat = _warming(slope), _warming((0.0, 0.0, 0.0))
    temp, t = warm.run.temp_C, warm.run.t
    assert np.abs(temp - (25.0 + t / 60.0)).max() <= 1 / 32 + 5 * 0.01  # within the quantum and the noise
    assert np.all(np.diff(np.unique(temp)) >= 1 / 16 - 1e-12)  # 1/16 deg C steps
    # The same noise in both: the outputs differ by the thermal bias alone; over the last dwell
    # it is slope x the measured warming.
    last = slice(-1000, None)
    bias_end = (warm.run.outputs[last] - flat.run.outputs[last]).mean(axis=0)
    measured_dT = temp[last].mean() - 25.0
    np.testing.assert_allclose(bias_end, np.asarray(slope) * measured_dT, rtol=2e-3)
    assert measured_dT == pytest.approx(t[last].mean() / 60.0, abs=0.01)  # 1 deg C a minute
    sim = warm.run.meta.extra["simulated"]
    assert (sim["warming_C_per_h"], sim["bias_thermal_slope_per_C"], sim["temp_start_C"]) == (60.0, list(slope), 25.0)


def test_a_module_asked_to_report_its_temperature_reports_a_steady_one():
    rng = np.random.default_rng(1)
    config = with_overrides(preset("table4-exp1", rng), sample_rate_hz=50.0, report_temperature=True)
    temp = simulate(config, rng).run.temp_C
    assert temp is not None and set(np.unique(temp)) <= {25.0 - 1 / 16, 25.0, 25.0 + 1 / 16}


def test_a_warming_run_streamed_in_blocks_is_the_run_made_whole(tmp_path):
    whole_rng, streamed_rng = np.random.default_rng(5), np.random.default_rng(5)
    changes = dict(sample_rate_hz=50.0, warming_C_per_h=10.0, bias_thermal_slope_per_C=(0.1, 0.2, -0.3),
                   angle_noise_arcsec=1.0)
    config = with_overrides(preset("table4-exp1", whole_rng), **changes)
    preset("table4-exp1", streamed_rng)
    write_run(tmp_path / "whole.csv", simulate(config, whole_rng).run)
    simulate_to_file(config, streamed_rng, tmp_path / "streamed.csv", block_samples=333)
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert (tmp_path / "streamed.json").read_text() == (tmp_path / "whole.json").read_text()
    assert streamed_rng.bit_generator.state == whole_rng.bit_generator.state
    assert read_run(tmp_path / "streamed.csv").temp_C is not None
