"""`triadcal simulate --warming-C-per-h --thermal-slope` (issue 26): a warming module's run holds
temp_C, and each option's range is checked at parse time."""
import json

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.runfile import read_run


def test_a_warming_module_with_a_thermal_slope_writes_its_temperature(tmp_path):
    out = tmp_path / "warm"
    assert main(["simulate", "--preset", "static-12", "--rate-hz", "20", "--positions", "6", "--dwell-s", "30",
                 "--warming-C-per-h", "30", "--thermal-slope", "1", "-0.5", "0.25", "--out", str(out)]) == 0
    run = read_run(out / "run.csv")
    assert run.temp_C is not None
    assert run.temp_C[-1] - run.temp_C[0] == pytest.approx(run.duration_s / 120.0, abs=0.1)
    sim = json.loads((out / "run.json").read_text())["simulated"]
    assert (sim["warming_C_per_h"], sim["bias_thermal_slope_per_C"]) == (30.0, [1.0, -0.5, 0.25])


def test_without_the_options_the_run_has_no_temperature(tmp_path):
    assert main(["simulate", "--preset", "static-12", "--rate-hz", "10", "--out", str(tmp_path)]) == 0
    assert read_run(tmp_path / "run.csv").temp_C is None
    assert np.isfinite(read_run(tmp_path / "run.csv").outputs).all()


@pytest.mark.parametrize("option, values, allowed", [
    ("--warming-C-per-h", ["100"], "[-60, 60] degC/h"),
    ("--thermal-slope", ["1", "50", "0"], "[-20, 20] output units/degC"),
])
def test_an_option_out_of_range_is_refused_naming_it(tmp_path, capsys, option, values, allowed):
    with pytest.raises(SystemExit) as exit_info:
        main(["simulate", option, *values, "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: " in err and allowed in err
