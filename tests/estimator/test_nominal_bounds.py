"""A nominal K that is not positive and finite, or a W0 no sensor has, is refused wherever a
nominal is made: the value itself, a run's sidecar, import's options."""
from __future__ import annotations

import json

import pytest

from triadcal.app.cli import main
from triadcal.estimator.errors import InputError
from triadcal.estimator.model import TriadParams
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.results import CalibrationResult, parameter_set_from_model
from triadcal.estimator.runfile import RunFileError, read_run


@pytest.mark.parametrize("K, W0, named", [
    ((174.0, -174.0, 174.0), (1500.0,) * 3, "nominal K_y = -174 mV/g"),
    ((174.0, 0.0, 174.0), (1500.0,) * 3, "nominal K_y = 0 mV/g"),
    ((174.0, 174.0, float("nan")), (1500.0,) * 3, "nominal K_z = nan mV/g"),
    ((174.0,) * 3, (1500.0, 1e300, 1500.0), r"nominal W0_y = 1e\+300 mV"),
    ((174.0,) * 3, (float("inf"), 0.0, 0.0), "nominal W0_x = inf mV"),
])
def test_the_value_refuses_what_no_datasheet_states(K, W0, named):
    with pytest.raises(InputError, match=named):
        Nominal(K, W0)


def test_a_seed_and_a_counts_nominal_are_values():
    assert Nominal().K == (174.0,) * 3
    assert Nominal((4096.0,) * 3, (32768.0,) * 3, "counts").W0 == (32768.0,) * 3


def _run(tmp_path, K):
    (tmp_path / "run.csv").write_text("t_s,lambda1_deg,lambda2_deg,wx_mV,wy_mV,wz_mV\n0,0,0,1674,1500,1500\n"
                                      "0.01,0,0,1674,1500,1500\n")
    (tmp_path / "run.json").write_text(json.dumps({"format": "accel-triad-run/1", "R_nominal_mm": [133, 25, 36],
                                                   "K_nominal_mV_per_g": K, "W0_nominal_mV": [1500] * 3}))
    return tmp_path / "run.csv"


def test_a_sidecar_with_a_negative_nominal_scale_is_refused_naming_the_file(tmp_path):
    with pytest.raises(RunFileError, match=r"run.json: nominal K_x = -174 mV/g: a scale factor must be a positive"):
        read_run(_run(tmp_path, [-174, 174, 174]))


def test_calibrate_never_prints_a_negative_deviation_sigma(tmp_path, capsys):
    assert main(["calibrate", str(_run(tmp_path, [-174, 174, 174])), "--method", "static"]) == 2
    err = capsys.readouterr().err
    assert "run.json: nominal K_x = -174" in err and "± -" not in err and len(err.strip().splitlines()) == 1


def test_import_refuses_a_negative_nominal_option(tmp_path, capsys):
    (tmp_path / "rec.txt").write_text("0 1674 1500 1500\n0.01 1674 1500 1500\n")
    assert main(["import", str(tmp_path / "rec.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "mV",
                 "--K-nominal", "-174", "-o", str(tmp_path / "run.csv")]) == 2
    err = capsys.readouterr().err
    assert "--K-nominal: nominal K_x = -174 mV/g" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run.csv").exists()


def test_a_result_with_an_absurd_nominal_shows_no_deviations_against_it():
    values = parameter_set_from_model(TriadParams(K=[174.0] * 3, W0=[1500.0] * 3))
    result = CalibrationResult("truth", values, None, 1.0, 1, extra={"nominal": {"K": [-174] * 3, "W0": [1500] * 3}})
    assert result.nominal() is None
