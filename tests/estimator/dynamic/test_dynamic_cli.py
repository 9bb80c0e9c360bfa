"""Done-when of issue 4: `triadcal calibrate RUN.csv --method dynamic` on a table4-exp1 run
gives every parameter within 3 sigma of the truth, and writes the estimate history."""
import csv

from triadcal.app.cli import main
from triadcal.estimator.results import CalibrationResult


def test_calibrate_table4_exp1_run_from_the_command_line(tmp_path, capsys):
    assert main(["simulate", "--preset", "table4-exp1", "--seed", "4", "--out", str(tmp_path)]) == 0
    out, track = tmp_path / "dynamic.json", tmp_path / "track.csv"
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "dynamic", "-o", str(out),
                 "--track", str(track)]) == 0
    printed = capsys.readouterr().out
    assert "methodical error budget" in printed and "angle delay" in printed
    assert "offset_ms" in printed and "drift_ppm" in printed          # the two clocks (METHOD.md 9)

    result, truth = CalibrationResult.load(out), CalibrationResult.load(tmp_path / "truth.json")
    assert result.method == "dynamic"
    checked = 0
    for name, value in result.flat().items():
        true = truth.flat().get(name)
        if true is not None:
            sigma = result.flat_sigma()[name]
            assert abs(value - true) <= 3 * sigma, (name, value, true, sigma)
            checked += 1
    assert checked == 20                                      # the 18 and the two clocks' offset and drift
    # Table 4's accuracy or better (the seed's errors: dK 0.02 %, dW0 0.1 mg, angles 0.5', dR 1 mm).
    assert result.flat_sigma()["K_z"] / 174.0 * 100 < 0.02
    assert result.flat_sigma()["dR_x"] < 1.0

    rows = list(csv.DictReader(track.open()))
    assert len(rows) > 9000                                   # 100 Hz steps over 100 s
    assert rows[0]["regime"] == "still" and rows[-1]["regime"] == "oscillation"
    assert float(rows[-1]["sigma_dR_x"]) < 0.1 * float(rows[0]["sigma_dR_x"])   # the prior, 9 mm, to < 0.9 mm


def test_track_only_with_the_dynamic_method(tmp_path, capsys):
    assert main(["simulate", "--preset", "static-12", "--seed", "1", "--dwell-s", "5", "--out", str(tmp_path)]) == 0
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static", "--track",
                 str(tmp_path / "h.csv")]) == 2
    assert "--track applies to the dynamic method only" in capsys.readouterr().err


def test_a_start_offset_beyond_the_pull_in_is_one_line_and_exit_2(tmp_path, capsys):
    """Beyond the +-100 ms the filter follows; a run's own timing beyond it goes the same way
    (TimingError, test_dynamic_timing)."""
    assert main(["simulate", "--preset", "table4-exp1", "--rate-hz", "100", "--still-s", "1", "--oscillation-s", "2",
                 "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "dynamic", "-o", str(tmp_path / "r.json"),
                 "--angle-offset-ms", "150"]) == 2
    err = capsys.readouterr().err.strip()
    assert "must be within +-100 ms" in err and "--angle-offset-ms" in err and "\n" not in err, err
    assert not (tmp_path / "r.json").exists()
