"""Result tables: deviations from nominal by hand, and the comparison's differences and errors in sigmas."""
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.results import CalibrationResult, ParameterSet, nominal_extra
from triadcal.estimator.tables import comparison_table, result_table

ANGLES = {"alpha_x": -18.0, "alpha_y": 30.0, "beta_x": -24.0, "beta_z": -12.0, "gamma_y": 18.0, "gamma_z": -30.0}


def result(method, K, W0, angles, sigma=0.1, unit="mV"):
    values = ParameterSet(K, W0, angles)
    sigmas = ParameterSet((sigma,) * 3, (sigma,) * 3, {n: (None if v is None else sigma) for n, v in angles.items()})
    extra = nominal_extra(Nominal((174.0,) * 3, (1500.0,) * 3, unit))
    return CalibrationResult(method, values, sigmas, 100.0, 10000, extra=extra)


def row(text, name):
    return next(line for line in text.splitlines() if line.split()[0] == name)


def test_deviation_from_nominal_in_percent_mg_and_arcmin():
    r = result("static", (175.74, 174.0, 172.26), (1501.74, 1500.0, 1498.26), ANGLES, sigma=0.174)
    text = result_table(r)
    assert row(text, "K_x").endswith("+1.0000 ± 0.1000 %")
    assert row(text, "K_z").endswith("-1.0000 ± 0.1000 %")
    assert row(text, "W0_x").endswith("+10.000 ± 1.000 mg")
    assert row(text, "gamma_z").endswith("-30.00 ± 0.17 arcmin")
    assert "175.7400 ± 0.1740" in row(text, "K_x")


def test_counts_results_are_labelled_in_counts():
    r = result("scalar", (4069.0, 4046.0, 4070.0), (33124.0, 33275.0, 32364.0),
               {**ANGLES, "alpha_y": None}, unit="counts")
    text = result_table(r, Nominal((4096.0,) * 3, (32768.0,) * 3, "counts"))
    assert "counts/g" in row(text, "K_x") and " counts " in row(text, "W0_x") + " "
    assert row(text, "alpha_y").split()[1] == "-"
    assert row(text, "W0_x").endswith(f"{(33124 - 32768) / 4096 * 1e3:+.3f} ± {0.1 / 4096 * 1e3:.3f} mg")


def test_comparison_differences_and_errors_in_sigmas():
    a = result("static", (174.0, 174.0, 174.0), (1500.0,) * 3, ANGLES, sigma=0.2)
    b = result("scalar", (174.5, 174.0, 174.0), (1500.0,) * 3,
               {"alpha_x": -20.0, "beta_x": -26.0, "gamma_y": 16.0, "alpha_y": None, "beta_z": None, "gamma_z": None},
               sigma=0.25)
    truth = CalibrationResult("truth", ParameterSet((174.1, 174.0, 174.0), (1500.0,) * 3, ANGLES), None, 0.0, 0)
    scalar_truth = ParameterSet((174.1, 174.0, 174.0), (1500.0,) * 3,
                                {"alpha_x": -19.0, "beta_x": -26.0, "gamma_y": 16.0})
    text = comparison_table([("a", a), ("b", b)], truth, [None, scalar_truth])
    k = row(text, "K_x").split()
    assert "0.5000" in k  # b - a
    assert k[-2:] == ["-0.50", "+1.60"]  # (174.0 - 174.1) / 0.2 and (174.5 - 174.1) / 0.25
    alpha = row(text, "alpha_x").split()
    assert alpha[-2:] == ["+0.00", "-4.00"]  # the scalar column against the truth in its own frame
    assert "-" in alpha  # different frames: no difference shown
    assert row(text, "axes_xy")
