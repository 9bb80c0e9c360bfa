"""The stand timeline (the simulated and CANopen stands) follows the laws beyond one harmonic."""
import numpy as np
import pytest

from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.motion_laws import MultiHarmonicLaw, SegmentLaw
from triadcal.plugins.api import LimitError
from triadcal.plugins.kinematics import StandTimeline

LAWS = [
    MultiHarmonicLaw(((150 * DEG, 18.0, 0.0), (10 * DEG, 6.0, 0.0)), ((80 * DEG, 12.0, 0.5),), 0.5, 20.0, 5.0),
    SegmentLaw(((60 * DEG, 2.0), (-30 * DEG, 1.0)), ((20 * DEG, 4.0),), 40 * DEG, 0.5, 15.0),
]


@pytest.mark.parametrize("law", LAWS, ids=["multiharmonic", "segments"])
def test_the_stand_timeline_follows_the_law_and_refuses_one_beyond_its_limits(law):
    timeline = StandTimeline(0.0)
    end = timeline.start_trajectory(5.0, law, StandLimits(300 * DEG, 300 * DEG))
    t = np.linspace(0.0, law.duration_s, 400)
    np.testing.assert_allclose(timeline.evaluate(end - law.duration_s + t).angle, law.evaluate(t).angle, atol=1e-9)
    with pytest.raises(LimitError, match="peak rate"):
        StandTimeline(0.0).start_trajectory(0.0, law, StandLimits(50 * DEG, 300 * DEG))
