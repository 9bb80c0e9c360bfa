"""`triadcal record` on the simulated devices: a recorded run that calibrates; clear input errors."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.runfile import read_run
from triadcal.estimator.simulate import preset
from triadcal.estimator.static import calibrate_static


def test_record_a_static_plan_instantly_and_calibrate_the_export(tmp_path, capsys):
    args = ["record", "--instant", "--trajectory", "static-6", "--dwell-s", "10", "--level", "sim",
            "--set", "preset=static-12", "--set", "seed=5", "--set", "noise_mg=2", "--stand-set", "angle_rate_hz=50",
            "--out", str(tmp_path / "rec"), "--export", str(tmp_path / "run.csv")]
    assert main(args) == 0
    assert "complete: run complete: 90.0 s trajectory; 9000 samples" in capsys.readouterr().out
    run = read_run(tmp_path / "run.csv")
    info = run.meta.extra["recording"]
    assert info["complete"] and info["settings"]["device_settings"]["stand"] == {"angle_rate_hz": 50}
    assert "sim" in info["plugins"] and run.meta.level_check is not None
    result = calibrate_static(run, nonlinearity=False)
    truth = preset("static-12", np.random.default_rng(5)).truth.as_result().values.flat()
    for name in ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z"):
        assert abs(result.values.flat()[name] - truth[name]) < 5 * result.sigma.flat()[name], name


@pytest.mark.parametrize("args,message", [
    (["--stand", "nope"], "no stand named 'nope'; available: "),
    (["--set", "colour=red"], "--set colour: no chosen device has such a setting"),
    (["--stand-set", "angle_rate_hz"], "--stand-set 'angle_rate_hz': expected KEY=VALUE"),
    (["--module-set", "drop_probability=2"],
     "--module-set: module 'sim': setting 'drop_probability' = 2.0: above 1; it takes a number 0..1"),
    (["--stand-set", "preset=table9"], "--stand-set: stand 'sim': setting 'preset' = 'table9': not allowed; "
                                       "it takes one of table4-exp1, "),
    (["--instant", "--module-set", "drop_probability=0.5", "--stand-set", "peak_rate_deg_s=10"], None),
])
def test_bad_input_is_one_clear_line(tmp_path, capsys, args, message):
    code = main(["record", "--out", str(tmp_path / "rec"), *args])
    err = capsys.readouterr()
    if message is None:  # a trajectory beyond the stand's limits: a fault, recorded, exit 1
        assert code == 1 and "exceeds the stand's 10.0 deg/s" in err.out
    else:
        assert code == 2 and message in err.err and len(err.err.strip().splitlines()) == 1


def test_ctrl_c_becomes_the_runners_abort():
    import _thread
    import threading

    from triadcal.app.commands.record import _run_until_done_or_interrupted

    class Runner:
        abort = threading.Event()

        def run(self):
            _thread.interrupt_main()  # the operator presses Ctrl-C while the run goes on
            return "aborted" if self.abort.wait(10) else "not aborted"

    assert _run_until_done_or_interrupted(Runner()) == "aborted"
