"""The requirements calculator against seed Table 2 and against eqs. 6-8 directly."""
import math

import pytest

from triadcal.estimator.model import ARCMIN, DEG, G_STANDARD
from triadcal.estimator.requirements import stand_requirements


def test_reproduces_seed_table_2():
    r = stand_requirements(accuracy_class_mg=10.0, range_g=2.0, peak_rate_deg_s=75.0)
    # Table 2 as printed: 2', 2', 0.6 mg, 0.012 %, 4', 3.5 mm (to the table's rounding).
    assert r.levelling_arcmin == 2.0 and r.angle_sensor_arcmin == 2.0
    assert round(r.dW0_mg, 1) == 0.6
    assert round(r.dK_percent, 3) == 0.012
    assert r.dalpha_arcmin == 4.0
    # 3.3 mm from the exact rate; Table 2's 3.5 mm takes 0.6 mg and 1.3 rad/s.
    assert r.dR_mm == pytest.approx(3.5, rel=0.06)
    assert 0.6e-3 * G_STANDARD / 1.3**2 * 1e3 == pytest.approx(3.5, abs=0.05)


def test_equation_7_bound_holds_at_the_spec():
    for accuracy, n in ((10.0, 2.0), (3.0, 4.0), (30.0, 1.0)):
        r = stand_requirements(accuracy, n, 75.0)
        worst_mg = (1 + 2 * n) * r.levelling_arcmin * ARCMIN * 1e3  # eq. 7 in g units
        assert worst_mg <= accuracy / 3 + 1e-12
        assert r.levelling_arcmin <= r.levelling_limit_arcmin


def test_equation_8_lever_arm():
    r = stand_requirements(10.0, 2.0, 30.0)
    dW0_mps2 = r.dW0_mg * 1e-3 * G_STANDARD
    assert r.dR_mm * 1e-3 * (30 * DEG) ** 2 == pytest.approx(dW0_mps2)
    # A slower stand tolerates a larger lever-arm error, as 1 / rate^2.
    assert r.dR_mm / stand_requirements(10.0, 2.0, 75.0).dR_mm == pytest.approx((75 / 30) ** 2)


def test_finer_class_than_one_step_keeps_the_exact_bound():
    r = stand_requirements(1.0, 8.0, 75.0)
    assert 0 < r.levelling_arcmin < 1.0
    assert r.levelling_arcmin == pytest.approx(1e-3 / (3 * 17) / ARCMIN)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan])
def test_rejects_non_positive_inputs(bad):
    with pytest.raises(ValueError, match="accuracy class"):
        stand_requirements(accuracy_class_mg=bad)
