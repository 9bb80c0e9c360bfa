"""`triadcal import` takes an IMU's gyro columns (gx,gy,gz in --columns) into the run format, and
`calibrate --triad` takes the imported free-hand run (imu_tk's Xsens recording) by imu_tk's method."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.gyro.results import GyroResult
from triadcal.estimator.gyro.runfile import read_gyro_run
from triadcal.estimator.model import DEG
from triadcal.estimator.triad_frame import axis_sensitivities, inter_axis_angles_arcmin, parameter_set

PEER = Path(__file__).resolve().parents[2] / ".." / "shared" / "peers" / "imu_tk"
IMU_TK_KG_NOMINAL = "83.4"   # Xsens: some 4778 counts per rad/s


def _log(tmp_path, gyro_cells="0.1 -0.2 0.3"):
    source = tmp_path / "imu.txt"
    source.write_text("time ax ay az gx gy gz\n" + "".join(
        f"{0.01 * i:.2f} 1500 1500 1674 {gyro_cells}\n" for i in range(5)))
    return source


def test_gyro_columns_in_the_outputs_unit_keep_their_values_and_the_datasheet(tmp_path):
    out = tmp_path / "run.csv"
    assert main(["import", str(_log(tmp_path, "1510 1490 1500.5")), "--columns", "t_s,wx,wy,wz,gx,gy,gz",
                 "--unit", "mV", "--gyro-Kg-nominal", "10", "--gyro-B-nominal", "1500", "1501", "1502",
                 "-o", str(out)]) == 0
    imu = read_gyro_run(out)
    assert imu.gyro.tolist() == [[1510.0, 1490.0, 1500.5]] * 5
    assert imu.spec.Kg_nominal_per_dps == (10.0, 10.0, 10.0) and imu.spec.B_nominal == (1500.0, 1501.0, 1502.0)


def test_a_gyro_in_rad_s_is_written_in_deg_s_with_the_nominal_one_per_deg_s(tmp_path):
    out = tmp_path / "run.csv"
    assert main(["import", str(_log(tmp_path)), "--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "mV",
                 "--gyro-unit", "rad/s", "-o", str(out)]) == 0
    imu = read_gyro_run(out)
    assert imu.gyro[0] == pytest.approx(np.degrees([0.1, -0.2, 0.3]), abs=1e-6)
    assert imu.spec.Kg_nominal_per_dps == (1.0, 1.0, 1.0) and imu.spec.B_nominal == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("argv, parts", [
    (["--columns", "t_s,wx,wy,wz,gx,gy", "--unit", "mV"], ["--columns", "gx, gy, gz"]),
    (["--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "mV"], ["--gyro-Kg-nominal", "--gyro-B-nominal"]),
    (["--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "mV", "--gyro-unit", "counts"], ["--gyro-unit", "--unit mV"]),
    (["--columns", "t_s,wx,wy,wz,_,_,_", "--unit", "mV", "--gyro-unit", "deg/s"], ["--gyro-unit", "no gyro"]),
    (["--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "mV", "--gyro-unit", "deg/s", "--gyro-Kg-nominal", "1"],
     ["--gyro-Kg-nominal", "deg/s"]),
    (["--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "mV", "--gyro-Kg-nominal", "0", "--gyro-B-nominal", "0"],
     ["--gyro-Kg-nominal", "positive"]),
])
def test_gyro_options_that_do_not_fit_are_refused_in_one_line_before_writing(tmp_path, refused, argv, parts):
    assert main(["import", str(_log(tmp_path)), *argv, "-o", str(tmp_path / "run.csv")]) == 2
    refused(*parts)
    assert not (tmp_path / "run.csv").exists()


@pytest.fixture(scope="module")
def xsens_run(tmp_path_factory):
    if not (PEER / "xsens_gyro.txt").exists():
        pytest.skip(f"peer data not found at {PEER.resolve()} (shared/ must sit beside the repository)")
    d = tmp_path_factory.mktemp("xsens")
    acc, gyro = np.loadtxt(PEER / "xsens_acc.txt"), np.loadtxt(PEER / "xsens_gyro.txt")
    np.savetxt(d / "imu.txt", np.column_stack([acc, gyro[:, 1:]]), fmt="%.6f")
    assert main(["import", str(d / "imu.txt"), "--columns", "t_s,wx,wy,wz,gx,gy,gz", "--unit", "counts",
                 "--gyro-Kg-nominal", IMU_TK_KG_NOMINAL, "--gyro-B-nominal", "32768", "-o", str(d / "run.csv")]) == 0
    return d


def test_calibrate_triad_both_on_imu_tks_recording_agrees_with_imu_tk(xsens_run, capsys):
    accel, gyro = xsens_run / "a.json", xsens_run / "g.json"
    assert main(["calibrate", str(xsens_run / "run.csv"), "--triad", "both", "--method", "scalar",
                 "-o", str(accel), "--gyro-output", str(gyro)]) == 0
    assert "free-hand method" in capsys.readouterr().out
    assert json.loads(accel.read_text())["method"] == "scalar"
    result = GyroResult.load(gyro)
    assert result.method == "free-hand" and result.params.Gs is None
    peer = json.loads((PEER / "peer_results.json").read_text())["gyro"]
    peer_S = np.linalg.inv(np.array(peer["T"]) * peer["K_rad_s_per_count"]) * DEG   # counts per deg/s
    ours = parameter_set(result.params.Kg, result.params.B, result.params.angles_arcmin)
    # the CLI's detection is imu_tk's library default (its sweep), not its demo's: issue 27's 0.1 % and 5'
    assert np.abs(axis_sensitivities(ours) / np.linalg.norm(peer_S, axis=1) - 1).max() < 1e-3
    angles = inter_axis_angles_arcmin(ours)
    for pair, peer_angle in peer["axis_angle_deviation_from_90deg_arcmin"].items():
        assert abs(angles[pair] - peer_angle) < 5.0, pair


def test_the_free_hand_gyro_needs_the_scalar_method(xsens_run, refused):
    assert main(["calibrate", str(xsens_run / "run.csv"), "--triad", "both", "--method", "static"]) == 2
    refused("run.csv", "no angle readings", "--method scalar")
