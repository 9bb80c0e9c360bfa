"""`triadcal calibrate`, `compare` and `import` end to end, and their answers to bad input."""
import json

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.requirements import stand_requirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData, read_run, write_run
from triadcal.estimator.triad_frame import to_scalar_convention
from triadcal.estimator.verdict import judge, overall


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("static12")
    assert main(["simulate", "--preset", "static-12", "--seed", "5", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def results(simulated):
    paths = {}
    for method in ("static", "scalar"):
        paths[method] = simulated / f"{method}.json"
        assert main(["calibrate", str(simulated / "run.csv"), "--method", method, "-o", str(paths[method])]) == 0
    return paths


def within(result, truth_values, n_sigma):
    truth = truth_values.flat()
    checked = 0
    for name, value in result.flat().items():
        if value is not None and truth.get(name) is not None:
            sigma = result.flat_sigma()[name]
            assert abs(value - truth[name]) <= n_sigma * sigma, (name, value, truth[name], sigma)
            checked += 1
    return checked


def test_static_and_scalar_on_simulated_static_12_are_within_3_sigma_of_the_truth(simulated, results):
    truth = CalibrationResult.load(simulated / "truth.json")
    static = CalibrationResult.load(results["static"])
    scalar = CalibrationResult.load(results["scalar"])
    assert static.method == "static" and scalar.method == "scalar"
    assert within(static, truth.values, 3.0) == 21  # K, W0, six angles, nine K_ij
    assert within(scalar, to_scalar_convention(truth.values), 3.0) == 9
    assert static.values.stand is None and scalar.values.misalignment_arcmin["gamma_z"] is None


def test_calibrate_prints_values_sigmas_units_and_deviations(simulated, capsys):
    assert main(["calibrate", str(simulated / "run.csv"), "--method", "static"]) == 0
    out = capsys.readouterr().out
    k_row = next(line for line in out.splitlines() if line.startswith("K_x "))
    assert "±" in k_row and "mV/g" in k_row and k_row.endswith("%")
    assert next(line for line in out.splitlines() if line.startswith("W0_y ")).endswith("mg")
    assert next(line for line in out.splitlines() if line.startswith("gamma_z ")).endswith("arcmin")


def test_calibrate_prints_the_budget_and_the_verdict_at_the_session_k(simulated, capsys):
    assert main(["calibrate", str(simulated / "run.csv"), "--method", "static", "--coverage-k", "3"]) == 0
    out = capsys.readouterr().out
    assert "uncertainty budget" in out and "levelling dpsi (sens. /arcmin)" in out
    assert "U = k·u ≤ required, k = 3" in out and "dR required 3.3 mm at a peak rate of 75 deg/s" in out
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("verdict:"))
    row = next(line.split() for line in lines[start:] if line.startswith("W0_x "))
    assert float(row[3]) == pytest.approx(3 * float(row[2]), rel=2e-3)  # U = 3 u


def test_compare_shows_differences_and_errors_in_sigmas(simulated, results, capsys):
    assert main(["compare", str(results["static"]), str(results["scalar"]), "--truth",
                 str(simulated / "truth.json")]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    assert "scalar - static" in header and "truth" in header and "static err/sigma" in header
    row = next(line for line in out.splitlines() if line.startswith("K_x "))
    static, scalar = CalibrationResult.load(results["static"]), CalibrationResult.load(results["scalar"])
    truth = CalibrationResult.load(simulated / "truth.json")
    expected = (static.flat()["K_x"] - truth.flat()["K_x"]) / static.flat_sigma()["K_x"]
    assert f"{expected:+.2f}" in row
    assert f"{scalar.flat()['K_x'] - static.flat()['K_x']:.4f}" in row
    assert any(line.startswith("axes_xy ") for line in out.splitlines())


def test_compare_judges_every_result_by_the_one_rule_with_k_in_the_header(simulated, results, capsys):
    assert main(["compare", str(results["static"]), str(results["scalar"]), "--truth",
                 str(simulated / "truth.json"), "--coverage-k", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = next(line for line in lines if line.startswith("verdicts ("))
    assert "k = 3" in header and "peak rate of 75 deg/s" in header
    static, truth = CalibrationResult.load(results["static"]), CalibrationResult.load(simulated / "truth.json")
    nominal = static.nominal()
    expected = judge(static, nominal, stand_requirements(), 3.0, truth)
    w0 = next(v for v in expected if v.name == "W0_x")
    assert w0.expanded == pytest.approx(3 * static.flat_sigma()["W0_x"] / nominal.K[0] * 1e3)
    row = next(line for line in lines[lines.index(header):] if line.startswith("W0_x "))
    inside = "truth inside U" if w0.truth_inside else "truth OUTSIDE U"
    assert f"{w0.expanded:.4g} {w0.status}, {inside}" in row
    assert "not observable" in next(line for line in lines[lines.index(header):] if line.startswith("gamma_z "))
    assert lines[-1] == f"overall: static: {overall(expected)}   scalar: " + lines[-1].split("scalar: ")[1]


def test_a_static_run_of_5_s_dwells_is_found_from_its_sidecars_plan(tmp_path, capsys):
    assert main(["simulate", "--preset", "static-12", "--dwell-s", "5", "--rate-hz", "50", "--out", str(tmp_path)]) == 0
    sidecar = tmp_path / "run.json"
    assert json.loads(sidecar.read_text())["static_plan"]["dwell_s"] == 5.0
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static"]) == 0
    assert "12 dwell(s):" in capsys.readouterr().out
    # A sidecar that does not say (another tool's run): the message names the options to change
    doc = json.loads(sidecar.read_text())
    del doc["static_plan"]
    sidecar.write_text(json.dumps(doc))
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static"]) == 2
    err = capsys.readouterr().err
    assert "found 0 dwell position(s)" in err and "--min-dwell-s and --settle-s" in err and err.count("\n") == 1
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static", "--min-dwell-s", "2.5"]) == 0


@pytest.fixture(scope="module")
def bad_inputs(simulated, results, tmp_path_factory):
    """Files for the bad-input cases, by the names the cases use."""
    out = tmp_path_factory.mktemp("bad")
    run = read_run(simulated / "run.csv")
    write_run(out / "short.csv", run.slice(0, 3 * 66 * 100))  # three positions
    write_run(out / "free.csv", RunData(run.t, None, run.outputs, run.meta))
    (out / "bad.json").write_text("{not json")
    names = {"run": simulated / "run.csv", "short": out / "short.csv", "free": out / "free.csv",
             "bad_json": out / "bad.json", "run_json": simulated / "run.json", "static": results["static"]}
    return {k: str(v) for k, v in names.items()}


@pytest.mark.parametrize("args, message", [
    (["calibrate", "nope.csv", "--method", "static"], "nope.csv: no such file"),
    (["calibrate", "{run}", "--method", "static", "--first-samples", "1"], "--first-samples must be at least 2"),
    (["calibrate", "{run}", "--method", "scalar", "--min-dwell-s", "0"], "--min-dwell-s must be positive"),
    (["calibrate", "{run}", "--method", "dynamic", "--settle-s", "2"], "apply to the static and scalar methods only"),
    (["calibrate", "{run}", "--method", "static", "--threshold-multiplier", "3"], "applies to the scalar method only"),
    (["calibrate", "{short}", "--method", "scalar"], "found 3 dwell position(s); the scalar method needs at least 10"),
    (["calibrate", "{free}", "--method", "static"], "needs the stand's angle readings"),
    (["calibrate", "{run}", "--method", "static", "--coverage-k", "0"], "--coverage-k must be a positive number"),
    (["calibrate", "{run}", "--method", "scalar", "--levelling-from", "{static}"], "use it with --method static"),
    (["calibrate", "{run}", "--method", "static", "--levelling-from", "{static}"],
     "the levelling comes from a dynamic one"),
    (["calibrate", "{run}", "--method", "static", "--levelling-from", "missing.json"], "missing.json: no such file"),
    (["compare", "{bad_json}"], "not valid JSON"),
    (["compare", "{run_json}"], "run.json is a run's sidecar, not a result or a calibration file: "),
    (["compare", "{static}", "--truth", "missing.json"], "missing.json: no such file"),
    (["compare", "{static}", "--coverage-k", "0"], "--coverage-k must be a positive number"),
])
def test_bad_input_gets_one_line_and_exit_2(bad_inputs, capsys, args, message):
    argv = [a.format(**bad_inputs) for a in args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


# --- import ---

def write_text(path, lines):
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("sep", [" ", "\t", ",", ";"])
def test_import_reads_any_separator_and_skips_header_lines(tmp_path, sep):
    rows = [sep.join(f"{v:g}" for v in (0.01 * k, 33000 + k, 33100 - k, 32000 + 2 * k)) for k in range(50)]
    src = write_text(tmp_path / "rec.txt", ["exported by some tool", sep.join(["t", "x", "y", "z"]), *rows])
    out = tmp_path / "run.csv"
    assert main(["import", str(src), "--columns", "t_s,wx,wy,wz", "--unit", "counts", "--g", "9.81744",
                 "--K-nominal", "4096", "--W0-nominal", "32768", "-o", str(out)]) == 0
    run = read_run(out)
    assert run.samples == 50 and run.angles_rad is None
    assert np.allclose(run.outputs[7], [33007, 33093, 32014]) and run.t[7] == pytest.approx(0.07)
    assert run.meta.output_unit == "counts" and run.meta.g_mps2 == 9.81744
    assert run.meta.K_nominal_mV_per_g == (4096.0,) * 3 and run.meta.W0_nominal_mV == (32768.0,) * 3


def test_import_with_angle_columns_in_another_order_and_a_skipped_column(tmp_path):
    rows = [f"{k};{1500 + k};{1501};{1502};{10.0 * k};{0.5};7" for k in range(20)]
    src = write_text(tmp_path / "rec.csv", rows)
    out = tmp_path / "run.csv"
    assert main(["import", str(src), "--columns", "t_s,wx,wy,wz,lambda1_deg,lambda2_deg,_", "--unit", "mV",
                 "--R-nominal-mm", "133", "25", "36", "-o", str(out)]) == 0
    run = read_run(out)
    assert np.allclose(np.degrees(run.angles_rad[3]), [30.0, 0.5])
    assert run.meta.R_nominal_mm == (133.0, 25.0, 36.0) and run.meta.K_nominal_mV_per_g == (174.0,) * 3


@pytest.mark.parametrize("lines, options, message", [
    (["0 1 2 3", "0.01 1 2 x"], {}, "line 2: not a number"),
    (["0 1 2 3", "0.01 1 2"], {}, "line 2: 3 columns"),
    (["0 1 2 3", "0 1 2 3"], {}, "time not strictly increasing"),
    (["header only"], {}, "no data lines"),
    (["0 1 2 3"], {"--columns": ["t_s,wx,wy"]}, "missing wz"),
    (["0 1 2 3"], {"--columns": ["t_s,wx,wy,wq"]}, "unknown column(s) 'wq'"),
    (["0 1 2 3 4"], {"--columns": ["t_s,wx,wy,wz,lambda1_deg"]}, "both lambda1_deg and lambda2_deg"),
    (["0 1 2 3"], {"--unit": ["counts"]}, "wx, wy, wz is constant; give the datasheet's --K-nominal"),
    (["0 1 2 3 4 5"], {"--columns": ["t_s,wx,wy,wz,lambda1_deg,lambda2_deg"]}, "--R-nominal-mm"),
    (["0 1 2 3"], {"--K-nominal": ["1", "2"]}, "one value or three"),
])
def test_import_bad_input_gets_one_line_and_exit_2(tmp_path, capsys, lines, options, message):
    src = write_text(tmp_path / "rec.txt", lines)
    options = {"--columns": ["t_s,wx,wy,wz"], "--unit": ["mV"]} | options
    argv = ["import", str(src), "-o", str(tmp_path / "run.csv")] + [a for k, v in options.items() for a in (k, *v)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run.csv").exists()


def test_import_warns_on_a_constant_channel_outputs_in_degrees_and_angles_that_look_like_outputs(tmp_path, capsys):
    # the column map swapped: the outputs' columns hold angles in degrees (one of them constant), the
    # angle columns hold the outputs in mV
    rows = [f"{0.01 * k} {10.0 * k % 360} {45.0} {90 - k % 90} {1500 + k % 7} {1490 - k % 5}" for k in range(200)]
    src = write_text(tmp_path / "rec.txt", rows)
    assert main(["import", str(src), "--columns", "t_s,wx,wy,wz,lambda1_deg,lambda2_deg", "--unit", "mV",
                 "--R-nominal-mm", "133", "25", "36", "-o", str(tmp_path / "run.csv")]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning: rec.txt: ")]
    assert any("column wy is constant (45 mV) in all 200 rows" in w for w in warnings)
    # |f| = |W - 1500 mV| / 174 mV/g is far below 1 g for outputs of 0..360 "mV"
    assert any("200 of 200 samples read |f| outside 0.2..3 g" in w for w in warnings)
    assert any("column lambda1_deg reaches 1506" in w and "looks like an output" in w for w in warnings)
    assert len(warnings) == 4


def test_import_counts_without_a_datasheet_takes_the_nominal_from_the_data(simulated, tmp_path, capsys):
    run = read_run(simulated / "run.csv")
    counts = 32768 + (run.outputs - 1500) * (4096 / 174)
    np.savetxt(tmp_path / "rec.txt", np.column_stack([run.t, counts])[::4], fmt="%.3f")  # 25 Hz: every position
    out = tmp_path / "run.csv"
    assert main(["import", str(tmp_path / "rec.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "counts",
                 "-o", str(out)]) == 0
    assert "taken from the data" in capsys.readouterr().out
    meta = read_run(out).meta
    # each axis of static-12 sees +-1 g: half its range is its scale, its middle the zero, to the triad's errors
    assert meta.K_nominal_mV_per_g == pytest.approx((4096,) * 3, rel=0.05)
    assert meta.W0_nominal_mV == pytest.approx((32768,) * 3, abs=0.05 * 4096)
    assert main(["calibrate", str(out), "--method", "scalar"]) == 0


def test_import_missing_file(tmp_path, capsys):
    assert main(["import", str(tmp_path / "none.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "mV",
                 "-o", str(tmp_path / "run.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_imported_free_hand_counts_run_calibrates_with_the_scalar_method(simulated, tmp_path, capsys):
    """A whitespace text export in counts of a simulated run, imported and calibrated, gives the
    same scalar result as the run itself, scaled."""
    run = read_run(simulated / "run.csv")
    c = 4096 / 174
    np.savetxt(tmp_path / "rec.txt", np.column_stack([run.t, run.outputs * c]), fmt="%.6f", header="t x y z")
    out = tmp_path / "run.csv"
    assert main(["import", str(tmp_path / "rec.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "counts",
                 "--K-nominal", "4096", "--W0-nominal", "32768", "-o", str(out)]) == 0
    assert main(["calibrate", str(out), "--method", "scalar", "-o", str(tmp_path / "r.json")]) == 0
    assert "counts/g" in capsys.readouterr().out
    result = json.loads((tmp_path / "r.json").read_text())
    truth = to_scalar_convention(CalibrationResult.load(simulated / "truth.json").values)
    for k in range(3):
        assert abs(result["K_mV_per_g"][k] / c - truth.K_mV_per_g[k]) < 3 * result["sigma"]["K_mV_per_g"][k] / c
        assert abs(result["W0_mV"][k] / c - truth.W0_mV[k]) < 3 * result["sigma"]["W0_mV"][k] / c
