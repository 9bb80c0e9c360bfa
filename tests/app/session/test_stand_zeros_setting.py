"""The stand's angle-sensor zeros from the profile into the run's sidecar (METHOD.md section 10)."""
import json

import pytest

from triadcal.app.session.profile import ProfileError, load_profile, profile_path
from triadcal.app.session.settings import SessionSettings
from triadcal.estimator.uncertainty import StandAccuracy


def test_the_sim_profile_states_its_zeros_and_the_sidecar_carries_them():
    settings = SessionSettings.from_profile(load_profile("sim"))
    accuracy = StandAccuracy.from_json(settings.meta().extra["stand_accuracy"])
    assert accuracy.angle_zero_sigma_arcmin == 0.2 and accuracy.angle_sensor_sigma_arcmin == 0.2


def test_a_profile_s_zero_sigma_must_be_a_positive_number(tmp_path):
    doc = json.loads(profile_path("sim").read_text())
    doc["session"]["angle_zero_sigma_arcmin"] = "6'"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ProfileError, match="bad.json: key 'session.angle_zero_sigma_arcmin' must be a positive"):
        load_profile(str(path))
