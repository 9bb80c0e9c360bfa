"""`simulate` streams a run to disk block by block (issue 25), and the samples stay those of a
run made whole for the same seed, to the bit."""
import numpy as np
import pytest

from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, simulate_to_file, with_overrides


@pytest.mark.parametrize("name, changes", [
    ("table4-exp1", {"angle_noise_arcsec": 2.0, "angle_quantum_arcsec": 1.0}),
    ("static-12", {"angle_noise_arcsec": 1.0}),
    ("random-dynamic", {}),
])
def test_a_run_streamed_in_blocks_is_the_run_made_whole(tmp_path, name, changes):
    whole_rng, streamed_rng = np.random.default_rng(7), np.random.default_rng(7)
    config = with_overrides(preset(name, whole_rng), sample_rate_hz=50.0, **changes)
    preset(name, streamed_rng)
    made = simulate(config, whole_rng)
    write_run(tmp_path / "whole.csv", made.run)
    written = simulate_to_file(config, streamed_rng, tmp_path / "streamed.csv", block_samples=333)
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert (tmp_path / "streamed.json").read_text() == (tmp_path / "whole.json").read_text()
    assert written.truth.to_json() == made.truth.to_json()
    assert (written.samples, written.duration_s) == (made.run.samples, made.run.duration_s)
    assert streamed_rng.bit_generator.state == whole_rng.bit_generator.state  # what follows draws the same
