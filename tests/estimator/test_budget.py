"""The seed's methodical error budget names the rate it uses: the platter's |w|, not one axis's."""
import numpy as np
import pytest

from triadcal.estimator.budget import methodical_budget
from triadcal.estimator.trajectory import HarmonicLaw, peak_rate_and_acceleration


def test_the_angle_delay_item_names_the_platters_peak_rate_and_why_it_exceeds_each_axis():
    law = HarmonicLaw()
    motion = law.evaluate(np.arange(0.0, law.duration_s, 1e-3))
    # |w| of METHOD.md section 4: w = (l2', cos(l2) l1', -sin(l2) l1'), so |w|^2 = l1'^2 + l2'^2
    platter = float(np.hypot(motion.rate[:, 0], motion.rate[:, 1]).max())
    per_axis, _ = peak_rate_and_acceleration(law)
    assert np.degrees(per_axis) == pytest.approx(75.4, abs=0.05) and np.degrees(platter) == pytest.approx(88.9, abs=0.1)
    delay = next(i for i in methodical_budget(law.duration_s, platter, 0.0, None).items if i.name == "angle delay")
    assert "|w| = 88.9 deg/s" in delay.basis and "each axis alone peaks lower" in delay.basis
    assert delay.mg == pytest.approx(1e3 * platter * 1e-5)   # g * rate * tau, in mg
