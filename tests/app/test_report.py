"""The session report: its content against physics and truth, the PDF, and the command."""
import re
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.app.history import HistoryStore
from triadcal.app.report import build_report
from triadcal.app.report.build import module_label
from triadcal.app.report.content import (
    ConvergenceTrack,
    budget_rows,
    differences,
    format_angle,
    residuals,
    table5_rows,
    truth_as_seen_by,
    verdicts,
)
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.requirements import RequirementStatus, stand_requirements
from triadcal.estimator.results import CalibrationResult, ResultFileError
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import StaticPlan


def page_count(path) -> int:
    return len(re.findall(rb"/Type\s*/Page[^s]", path.read_bytes()))


@pytest.fixture(scope="module")
def static_session():
    rng = np.random.default_rng(21)
    config = with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(12, dwell_s=20.0))
    return simulate(config, rng)


@pytest.fixture(scope="module")
def dynamic_session():
    """Table 4 experiment 1, shortened and at 200 Hz to keep the test fast."""
    rng = np.random.default_rng(22)
    config = preset("table4-exp1", rng)
    config = with_overrides(config, sample_rate_hz=200.0, trajectory=replace(config.trajectory, oscillation_s=20.0))
    return simulate(config, rng)


def test_residuals_of_the_true_model_are_the_white_noise(dynamic_session):
    sim = dynamic_session
    res = residuals(sim.truth, sim.run)
    noise = sim.config.imperfections.noise_mg
    assert not res.per_dwell
    np.testing.assert_allclose(res.rms_mg, noise, rtol=0.05)
    # 1-s means of white noise: sigma = noise / sqrt(200); the kinematics (rates from readings) add nothing visible
    z = res.mg / (noise / np.sqrt(sim.config.sample_rate_hz))
    assert np.sqrt(np.mean(z**2)) < 1.3 and np.abs(z).max() < 4.5
    np.testing.assert_allclose(res.noise_mg, noise / np.sqrt(200), rtol=0.1)


def test_residuals_show_a_lever_arm_error(dynamic_session):
    sim = dynamic_session
    truth = sim.truth
    off = tuple(x + 60.0 for x in truth.values.delta_R_mm)  # the lever arm wrong by 60 mm on every axis
    res = residuals(replace(truth, values=replace(truth.values, delta_R_mm=off)), sim.run)
    # w^2 |dR| is then up to 10 mg: the 1-s means are no longer white noise (RMS z near 1 for the truth)
    z = res.mg / res.noise_mg
    assert np.sqrt(np.mean(z**2)) > 1.8 and np.abs(z).max() > 4.5


def test_static_residuals_are_one_point_per_dwell_within_noise(static_session):
    sim = static_session
    res = residuals(sim.truth, sim.run)
    assert res.per_dwell and len(res.t) == 12
    assert np.abs(res.mg).max() < 4.5 * res.noise_mg.max()


def test_verdicts_follow_table2_and_the_coverage_factor(static_session):
    sim = static_session
    requirement = stand_requirements()  # seed Table 2: dW0 0.6 mg, dK 0.012 %, 4', 3.5 mm
    K = sim.run.meta.K_nominal_mV_per_g[0]
    sigma = replace(sim.truth.values, K_mV_per_g=(0.01 * K / 100, 0.02 * K / 100, 0.01 * K / 100),
                    W0_mV=(0.1 * K / 1000,) * 3, misalignment_arcmin={**sim.truth.values.misalignment_arcmin,
                                                                      "alpha_x": 3.0, "alpha_y": None},
                    nonlinearity_per_g=None, stand=None, delta_R_mm=None)
    values = replace(sim.truth.values, misalignment_arcmin={**sim.truth.values.misalignment_arcmin, "beta_z": None})
    result = CalibrationResult("static", values, sigma, 100.0, 10)
    by_name = {v.name: v for v in verdicts(result, sim.run, requirement, 1.0, sim.truth)}
    # 0.01 % and 0.02 % vs 0.0116 %
    assert by_name["K_x"].status is RequirementStatus.PASS and by_name["K_y"].status is RequirementStatus.FAIL
    assert by_name["W0_x"].sigma == pytest.approx(0.1) and by_name["W0_x"].status is RequirementStatus.PASS
    assert by_name["alpha_x"].status is RequirementStatus.PASS
    assert by_name["alpha_y"].status is RequirementStatus.NO_SIGMA
    assert by_name["beta_z"].status == "not observable"
    assert by_name["W0_x"].error == pytest.approx(0.0)
    tight = {v.name: v for v in verdicts(result, sim.run, requirement, 3.0)}
    # 9' > 4'; 0.3 mg < 0.58 mg
    assert tight["alpha_x"].status is RequirementStatus.FAIL and tight["W0_x"].status is RequirementStatus.PASS


def test_table5_layout_and_differences(dynamic_session):
    assert format_angle(72.0) == "1°12.0'" and format_angle(-30.24) == "-30.2'" and format_angle(None) == "-"
    assert format_angle(-143.0) == "-2°23.0'" and format_angle(59.97) == "1°0.0'"
    sim = dynamic_session
    dynamic = replace(sim.truth, method="dynamic")
    rows = table5_rows([dynamic, sim.truth])
    assert [r[0] for r in rows] == ["", "K x; y; z, mV/g", "W0 x; y; z, mV", "αy; βz; αx",
                                    "γz; βx; γy", "δψ; δθc estimated", "dR estimated, mm",
                                    "angle offset, ms; clock drift, ppm", "duration"]
    assert rows[3][1] == "30.0'; -12.0'; -18.0'"  # Table 4's alpha_y, beta_z, alpha_x
    assert rows[5][1] == "30.0'; -20.0'" and rows[6][1] == "(15.0; 9.0; 5.0)"
    assert rows[7][1] == "0.00; 0.0"                 # the simulated run's clocks agree (METHOD.md section 9)
    assert all(d == pytest.approx(0.0) for _, _, d, _ in differences(dynamic, sim.truth, sim.run))


def test_budget_is_the_dynamic_results_own_or_computed_for_the_run(static_session):
    sim = static_session
    rows, source = budget_rows(sim.run, [replace(sim.truth, method="static")])
    temperature = next(r for r in rows if r[0] == "temperature")
    assert float(temperature[2]) == pytest.approx(0.2 * sim.run.duration_s / 60, abs=1e-3)  # 0.2 mg/min
    assert "computed for this run" in source
    budget = {"items": [{"name": "angle delay", "mg": 0.01, "basis": "tau = 10 us"}], "total_rss_mg": 0.01}
    dynamic = replace(sim.truth, method="dynamic", extra={"budget": budget})
    rows, source = budget_rows(sim.run, [dynamic])
    assert rows[1] == ["angle delay", "tau = 10 us", "0.010"] and "dynamic method" in source


def test_track_csv_is_read_and_bad_ones_named(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("t_s,regime,W0_x,delta_lambda2,sigma_W0_x,sigma_delta_lambda2\n"
                    "0.5,still,1500,,17.4,\n1.0,oscillation,1501.5,,1.0,\n")
    h = ConvergenceTrack.from_csv(path)
    assert list(h.t) == [0.5, 1.0] and list(h.still) == [True, False]
    assert list(h.values["W0_x"]) == [1500, 1501.5] and np.isnan(h.values["delta_lambda2"]).all()
    bad = tmp_path / "bad.csv"
    bad.write_text("time,W0_x\n1,2\n")
    with pytest.raises(ResultFileError, match="bad.csv: row 1"):
        ConvergenceTrack.from_csv(bad)


def test_pdf_has_every_section_and_the_live_track(tmp_path, dynamic_session, static_session):
    from triadcal.estimator.dynamic import DynamicCalibrator

    sim = dynamic_session
    calibrator = DynamicCalibrator(sim.run.meta)
    calibrator.update(sim.run.t, sim.run.angles_rad, sim.run.outputs)
    dynamic = calibrator.result()
    static = replace(static_session.truth, method="static", samples=static_session.run.samples)
    out = build_report(sim.run, [static, dynamic, sim.truth], tmp_path / "r.pdf",
                       session={"serial": "SN-9", "track": calibrator.track})
    assert out.read_bytes()[:5] == b"%PDF-"
    # title, two result pages, comparison + budget, convergence, residuals
    assert page_count(out) == 6
    without = build_report(sim.run, [dynamic], tmp_path / "r1.pdf")
    assert page_count(without) == 4  # title, result, comparison + budget, residuals


def test_a_report_without_a_serial_says_so_instead_of_unknown_module(tmp_path, static_session):
    static = replace(static_session.truth, method="static", samples=static_session.run.samples)
    pdf = build_report(static_session.run, [static], tmp_path / "r.pdf").read_bytes()
    assert b"(Calibration report, a module without a serial number)" in pdf and b"unknown module" not in pdf
    assert module_label("SN-3") == "module SN-3"


def test_report_never_imports_pyplot(tmp_path, static_session):
    write_run(tmp_path / "run.csv", static_session.run)
    static_session.truth.save(tmp_path / "truth.json")
    replace(static_session.truth, method="static").save(tmp_path / "static.json")
    code = ("import sys; from triadcal.app.cli import main; "
            f"assert main(['report', r'{tmp_path / 'run.csv'}', '--results', r'{tmp_path / 'static.json'}', "
            f"'-o', r'{tmp_path / 'r.pdf'}']) == 0; "
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'; "
            "assert not any(m.startswith('PySide6') for m in sys.modules), 'Qt imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    assert page_count(tmp_path / "r.pdf") == 4


def test_command_writes_report_calibration_file_and_history(tmp_path, static_session, capsys):
    write_run(tmp_path / "run.csv", static_session.run)
    static_session.truth.save(tmp_path / "truth.json")
    replace(static_session.truth, method="static").save(tmp_path / "static.json")
    argv = ["report", str(tmp_path / "run.csv"), "--results", str(tmp_path / "static.json"),
            str(tmp_path / "truth.json"), "-o", str(tmp_path / "out" / "r.pdf"), "--serial", "SN-5",
            "--operator", "me", "--calibration-file", str(tmp_path / "cal.json"), "--db", str(tmp_path / "h.sqlite")]
    (tmp_path / "out").mkdir()   # an output's folder must exist (docs/ARCHITECTURE.md, files the program writes)
    assert main(argv) == 0
    assert page_count(tmp_path / "out" / "r.pdf") == 4  # title, result, comparison + budget, residuals
    cal = CalibrationFile.load(tmp_path / "cal.json")
    assert cal.record.serial == "SN-5" and cal.result.method == "static" and cal.record.run_file == "run.csv"
    with HistoryStore(tmp_path / "h.sqlite") as store:
        [stored] = store.calibrations("SN-5")
    assert stored.report_file.endswith("r.pdf")
    assert cal.record.temperature_C is None  # the run reported no temperature


def test_the_calibration_file_states_the_run_s_mean_temperature(tmp_path, static_session):
    run = static_session.run
    warming = np.linspace(24.0, 26.0, run.samples)
    write_run(tmp_path / "run.csv", replace(run, temp_C=warming))
    replace(static_session.truth, method="static").save(tmp_path / "static.json")
    assert main(["report", str(tmp_path / "run.csv"), "--results", str(tmp_path / "static.json"),
                 "-o", str(tmp_path / "r.pdf"), "--serial", "SN-5", "--calibration-file", str(tmp_path / "cal.json"),
                 "--no-history"]) == 0
    assert CalibrationFile.load(tmp_path / "cal.json").record.temperature_C == pytest.approx(25.0, abs=1e-6)


@pytest.mark.parametrize("extra, message", [
    (["--results", "TRUTH"], "every result is the truth"),
    (["--results", "STATIC", "--calibration-file", "c.json"], "--calibration-file needs --serial"),
    (["--results", "nowhere.json"], "nowhere.json: no such file"),
    (["--results", "STATIC", "--coverage", "0"], "--coverage-k must be a positive number"),
    (["--results", "STATIC", "--track", "nowhere.csv"], "nowhere.csv: no such file"),
    (["--results", "STATIC", "--serial", "SN-5", "--calibration-file", "c.json", "--db", "no/such/folder/h.sqlite"],
     "no/such/folder does not exist"),
])
def test_command_names_what_is_wrong(tmp_path, static_session, capsys, extra, message):
    write_run(tmp_path / "run.csv", static_session.run)
    static_session.truth.save(tmp_path / "truth.json")
    replace(static_session.truth, method="static").save(tmp_path / "static.json")
    extra = [str(tmp_path / "truth.json") if a == "TRUTH" else str(tmp_path / "static.json") if a == "STATIC" else a
             for a in extra]
    assert main(["report", str(tmp_path / "run.csv"), *extra, "-o", str(tmp_path / "r.pdf")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "r.pdf").exists()  # everything is checked before anything is written


def test_scalar_errors_are_taken_against_the_truth_in_its_own_frame(static_session, tmp_path):
    from triadcal.estimator.triad_frame import to_scalar_convention

    sim = static_session
    scalar = CalibrationResult("scalar", to_scalar_convention(sim.truth.values), None, 1.0, 1)
    build_report(sim.run, [scalar, sim.truth], tmp_path / "s.pdf")  # the scalar's null angles are no obstacle
    truth = truth_as_seen_by(scalar, sim.truth)
    errors = [v.error for v in verdicts(scalar, sim.run, stand_requirements(), 1.0, truth) if v.error is not None]
    assert len(errors) == 9 and max(abs(e) for e in errors) < 1e-9  # K, W0 and the three angles it observes


def test_the_result_page_s_budget_shows_each_part_in_deviation_units(static_session):
    from triadcal.app.report.pages import budget_table_rows
    from triadcal.estimator.static import calibrate_static

    result = calibrate_static(static_session.run)
    vs = verdicts(result, static_session.run, stand_requirements(), 2.0)
    rows = budget_table_rows(result.uncertainty_budget, vs)
    assert rows[0] == ["parameter", "unit", "type A", "levelling dpsi (2')", "levelling dtheta (2')",
                       "angle zero dlambda1 (2')", "angle zero dlambda2 (2')", "angle sensors, each position (2')", "u"]
    w0 = next(r for r in rows if r[0] == "dW0 x")  # by its display name, in deviation units
    by_name = {v.name: v for v in vs}
    assert w0[1] == "mg" and float(w0[-1]) == pytest.approx(by_name["W0_x"].sigma, abs=1e-3)
    parts = [float(x) for x in w0[2:-1]]
    assert np.sqrt(np.sum(np.square(parts))) == pytest.approx(by_name["W0_x"].sigma, abs=2e-3)  # u = RSS of its parts
