"""The methods' registry: what each row says a method observes is what its calibrator's result holds,
and the registry stays a table the result format can read."""
import ast
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from triadcal.estimator.methods import METHODS, PREFERENCE, RESULT_METHODS, ROWS, order, row_of
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import preset, simulate

REGISTRY = Path(__file__).resolve().parents[2] / "estimator" / "methods.py"
# A run each calibrating method can read: a 12-position static plan, the seed's dynamic law (at 200 Hz: fast).
RUNS = {"static": "static-12", "scalar": "static-12", "dynamic": "table4-exp1"}


@pytest.fixture(scope="module")
def results():
    out = {}
    for name, scenario in RUNS.items():
        rng = np.random.default_rng(0)
        config = preset(scenario, rng)
        out[name] = METHODS[name].calibrate(simulate(replace(config, sample_rate_hz=200.0), rng).run)
    return out


def test_every_calibrating_method_has_a_run_here():
    assert set(RUNS) == {m.name for m in ROWS if m.calibrator}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_a_calibrator_gives_a_result_of_its_own_method(results, name):
    assert isinstance(results[name], CalibrationResult) and results[name].method == name


@pytest.mark.parametrize("name", sorted(RUNS))
def test_what_a_row_says_it_observes_is_what_its_result_holds(results, name):
    row, values = METHODS[name], results[name].values
    assert (values.stand is not None and None not in values.stand.values()) == row.estimates_stand
    assert (values.delta_R_mm is not None) == row.estimates_lever_arm
    assert (values.timing is not None) == row.estimates_timing
    assert (None not in values.misalignment_arcmin.values()) == row.sees_orientation
    # K_ij by default, or only when asked where the command line's --nonlinearity asks for it
    on_request = "nonlinearity" in row.options
    assert (values.nonlinearity_per_g is not None) == (row.estimates_nonlinearity and not on_request)


def test_a_method_without_a_calibrator_says_so():
    with pytest.raises(ValueError, match="truth method calibrates no run"):
        METHODS["truth"].calibrate(None)


def test_a_result_file_names_a_method_that_is_no_derived_one():
    assert RESULT_METHODS == ("static", "scalar", "dynamic", "truth")
    with pytest.raises(ValueError, match="unknown method 'static corrected'"):
        CalibrationResult("static corrected", None, None, 0.0, 0)


def test_a_derived_method_is_its_base_methods_result_with_its_marker(results):
    corrected = replace(results["static"], extra={**results["static"].extra, "levelling_from": {}})
    assert row_of("static", corrected.extra) is METHODS["static corrected"]
    assert row_of("static", results["static"].extra) is METHODS["static"]
    for row in ROWS:
        if row.derived_from is not None:
            assert METHODS[row.derived_from].calibrator is not None and row.derived_by and row.calibrator is None


def test_the_tables_order_and_the_calibration_files_preference():
    assert [order(m) for m in ("static", "static corrected", "scalar", "dynamic", "truth")] == [0, 1, 2, 3, 4]
    assert PREFERENCE == ("dynamic", "static", "scalar")
    assert [m.name for m in ROWS if m.live] == ["static", "dynamic"]
    assert [m.name for m in ROWS if m.truth] == ["truth"]


def test_each_method_has_a_title_and_a_colour_of_its_own():
    assert len({m.title for m in ROWS}) == len({m.colour for m in ROWS}) == len(ROWS)


def test_the_registry_imports_no_estimator_module():
    """The result format reads the registry, and every method's module imports the result format:
    the registry names its calibrators by module instead of importing them."""
    imported = [node for node in ast.walk(ast.parse(REGISTRY.read_text()))
                if isinstance(node, ast.ImportFrom) and (node.level or "estimator" in (node.module or ""))
                or isinstance(node, ast.Import) and any("estimator" in a.name for a in node.names)]
    assert not imported, [ast.unparse(node) for node in imported]
