"""`triadcal study zeros`: one tiny Monte-Carlo point (one seed, 50 Hz, short runs) checked against
seed eq. 6: zeros of 20' move the static angles by about 20' and its stated u follows; the dynamic
method estimates dtheta_c and dlambda2 and keeps its noise-limited error."""
import csv

import pytest

from triadcal.app.cli import main


def test_zeros_study_shows_the_static_error_with_its_u_and_the_dynamic_invariance(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["study", "zeros", "--out", str(out), "--seeds", "1", "--rate-hz", "50", "--zero-arcmin", "0,20",
                 "--oscillation-s", "20", "--dwell-s", "4", "--processes", "1"]) == 0
    rows = {(r["method"], r["angle_zero_arcmin"]): {k: float(v) for k, v in r.items() if k != "method"}
            for r in csv.DictReader((out / "zeros.csv").open())}
    static, dynamic = rows["static", "20"], rows["dynamic", "20"]
    assert static["levelling_arcmin"] == 2
    assert static["angles_rms_error_arcmin"] > 8 > 2 * rows["static", "0"]["angles_rms_error_arcmin"]
    assert static["angles_rms_u_arcmin"] > 0.6 * static["angles_rms_error_arcmin"]
    # the same seed and noise at both points: the zeros change the dynamic estimate by a trifle
    assert dynamic["angles_rms_error_arcmin"] == pytest.approx(rows["dynamic", "0"]["angles_rms_error_arcmin"],
                                                               rel=0.05)
    assert (out / "zeros.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "20'" in capsys.readouterr().out
