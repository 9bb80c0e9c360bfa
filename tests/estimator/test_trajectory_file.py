"""The trajectory file: a law or a static plan round-trips, a bad document names its key."""
import json

import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.estimator.trajectory_file import (
    TrajectoryFileError,
    load_trajectory,
    save_trajectory,
    trajectory_from_json,
    trajectory_to_json,
)


def test_trajectories_round_trip(tmp_path):
    law = HarmonicLaw(A1_rad=240 * DEG, T1_s=20.0, A2_rad=300 * DEG, T2_s=46.0, still_s=1.7, oscillation_s=35.5,
                      ramp_s=14.8)
    save_trajectory(tmp_path / "p.json", law, name="test", predicted_sigma={"dR_x": 1.1})
    back = load_trajectory(tmp_path / "p.json")
    assert back.duration_s == pytest.approx(law.duration_s)
    t = np.linspace(0, law.duration_s, 500)
    np.testing.assert_allclose(back.evaluate(t).angle, law.evaluate(t).angle, atol=1e-12)
    plan = StaticPlan.standard(6, dwell_s=5.0, move_s=2.0)
    again = trajectory_from_json(json.loads(json.dumps(trajectory_to_json(plan))))
    np.testing.assert_allclose(np.array(again.positions_rad), np.array(plan.positions_rad), atol=1e-12)


@pytest.mark.parametrize("doc, fragment", [
    ({"format": "other"}, "key 'format'"),
    ({"format": "triadcal-motion-profile/1", "law": "spiral"}, "key 'law'"),
    ({"format": "triadcal-motion-profile/1", "law": "harmonic", "A1_deg": 360, "T1_s": -1}, "key 'T1_s'"),
    ({"format": "triadcal-motion-profile/1", "law": "static", "positions_deg": [[0]], "dwell_s": 1, "move_s": 1},
     "key 'positions_deg'"),
])
def test_bad_trajectories_name_the_key(doc, fragment):
    with pytest.raises(TrajectoryFileError, match=fragment):
        trajectory_from_json(doc, "p.json")


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(TrajectoryFileError, match="nope.json: no such file"):
        load_trajectory(tmp_path / "nope.json")
