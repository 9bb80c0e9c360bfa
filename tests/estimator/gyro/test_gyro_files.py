"""The gyro's files: a run with gyro columns round trip (and one without reads as before), the result format."""
import json

import numpy as np
import pytest

from triadcal.estimator.atomic import WriteError
from triadcal.estimator.gyro.model import GyroParams, Site
from triadcal.estimator.gyro.results import GyroResult, GyroResultError, GyroUncertainty, TypeB, flat
from triadcal.estimator.gyro.runfile import GyroRun, GyroSpec, read_gyro_run, write_gyro_run
from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_run, write_run

SPEC = GyroSpec((10.0, 10.0, 10.0), (1500.0, 1500.0, 1500.0))


def _run(n: int = 50) -> RunData:
    rng = np.random.default_rng(0)
    t = np.arange(n) / 100.0
    return RunData(t, rng.normal(0, 1, (n, 2)), rng.normal(1500, 100, (n, 3)), RunMeta())


def test_a_run_with_gyro_columns_round_trips(tmp_path):
    run, gyro = _run(), np.random.default_rng(1).normal(1500, 50, (50, 3))
    write_gyro_run(tmp_path / "imu.csv", GyroRun(run, gyro, SPEC, Site(55.75, 30.0)))
    header = (tmp_path / "imu.csv").read_text().splitlines()[0]
    assert header == "t_s,lambda1_deg,lambda2_deg,wx_mV,wy_mV,wz_mV,gx_mV,gy_mV,gz_mV"
    back = read_gyro_run(tmp_path / "imu.csv")
    np.testing.assert_allclose(back.gyro, gyro, atol=1e-6)
    np.testing.assert_allclose(back.run.outputs, run.outputs, atol=1e-6)
    assert back.spec == SPEC and back.site == Site(55.75, 30.0)
    sidecar = json.loads((tmp_path / "imu.json").read_text())
    assert sidecar["gyro"] == {"Kg_nominal_per_dps": [10.0] * 3, "B_nominal": [1500.0] * 3}
    np.testing.assert_allclose(read_run(tmp_path / "imu.csv").outputs, run.outputs, atol=1e-6)  # as before


def test_a_run_without_gyro_columns_reads_as_an_accelerometer_run(tmp_path):
    write_run(tmp_path / "acc.csv", _run())
    back = read_gyro_run(tmp_path / "acc.csv")
    assert back.gyro is None and back.spec is None and back.run.samples == 50


def test_gyro_columns_without_the_sidecars_block_are_refused_naming_the_fix(tmp_path):
    write_gyro_run(tmp_path / "imu.csv", GyroRun(_run(), np.ones((50, 3)), SPEC))
    doc = json.loads((tmp_path / "imu.json").read_text())
    del doc["gyro"]
    (tmp_path / "imu.json").write_text(json.dumps(doc))
    with pytest.raises(RunFileError, match="imu.json: the run has gyro columns but the sidecar no 'gyro' block"):
        read_gyro_run(tmp_path / "imu.csv")


def test_an_empty_gyro_cell_is_refused_naming_its_row_and_column(tmp_path):
    write_gyro_run(tmp_path / "imu.csv", GyroRun(_run(), np.ones((50, 3)), SPEC))
    lines = (tmp_path / "imu.csv").read_text().splitlines()
    cells = lines[5].split(",")
    cells[7] = ""
    lines[5] = ",".join(cells)
    (tmp_path / "imu.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFileError, match="imu.csv: row 6, column gy_mV: not a finite number"):
        read_gyro_run(tmp_path / "imu.csv")


def test_a_non_finite_gyro_output_is_not_written(tmp_path):
    gyro = np.ones((50, 3))
    gyro[3, 2] = np.nan
    with pytest.raises(WriteError, match="row 5, column gz_mV"):
        write_gyro_run(tmp_path / "imu.csv", GyroRun(_run(), gyro, SPEC))
    assert not (tmp_path / "imu.csv").exists()


def _result(with_gs: bool) -> GyroResult:
    params = GyroParams(Kg=[10.1, 9.9, 10.0], B=[1501.0, 1499.0, 1500.5],
                        angles_arcmin={"alpha_x": 12.5, "gamma_z": -3.0},
                        Gs=np.arange(9.0).reshape(3, 3) / 100 if with_gs else None)
    budget = {name: GyroUncertainty(0.01 + k / 1000, (TypeB("angle zero dlambda2", 2.0, "arcmin", 0.5 * k),))
              for k, name in enumerate(flat(params))}
    return GyroResult("rate-table", params, budget, "mV", "a note", 450.0, 112710)


@pytest.mark.parametrize("with_gs", [True, False])
def test_the_result_format_round_trips_through_its_file(tmp_path, with_gs):
    result = _result(with_gs)
    result.save(tmp_path / "gyro.json")
    doc = json.loads((tmp_path / "gyro.json").read_text())
    assert doc["format"] == "gyro-triad-result/1" and doc["method"] == "rate-table"
    assert set(doc["sigma"]) == {"Kg", "B", "misalignment_arcmin", "g_sensitivity_dps_per_g"}
    back = GyroResult.load(tmp_path / "gyro.json")
    assert back.to_json() == result.to_json()
    assert flat(back.sigma())["alpha_x"] == pytest.approx(np.hypot(0.01 + 6 / 1000, 0.5 * 6 * 2.0))  # seventh name


def test_a_result_of_another_format_is_refused_naming_the_file(tmp_path):
    (tmp_path / "acc.json").write_text(json.dumps({"format": "accel-triad-result/1"}))
    with pytest.raises(GyroResultError, match="acc.json: key 'format' is 'accel-triad-result/1'"):
        GyroResult.load(tmp_path / "acc.json")
