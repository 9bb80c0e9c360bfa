"""Numeric options of the commands that make or plan runs: refused at parse time, naming the option and its range."""
import pytest

from triadcal.app.cli import main
from triadcal.app.commands.option_types import MAX_DWELL_S, MAX_RATE_HZ, MAX_SEGMENT_S

REFUSED = [
    (["simulate", "--out", "OUT"], "--rate-hz", "1e7", f"(0, {MAX_RATE_HZ:g}] Hz"),
    (["simulate", "--out", "OUT"], "--rate-hz", "nan", f"(0, {MAX_RATE_HZ:g}] Hz"),
    (["simulate", "--out", "OUT"], "--rate-hz", "0", f"(0, {MAX_RATE_HZ:g}] Hz"),
    (["simulate", "--out", "OUT"], "--oscillation-s", "1e9", f"[0, {MAX_SEGMENT_S:g}] s"),  # 0: a still run
    (["simulate", "--out", "OUT"], "--still-s", "-1", f"[0, {MAX_SEGMENT_S:g}] s"),
    (["simulate", "--out", "OUT"], "--dwell-s", "inf", f"(0, {MAX_DWELL_S:g}] s"),
    (["simulate", "--out", "OUT"], "--seed", "-1", "[0, 9223372036854775807]"),
    (["simulate", "--out", "OUT"], "--modules", "65", "[1, 64]"),
    (["simulate", "--out", "OUT"], "--noise-mg", "-0.1", "[0, 1000] mg"),
    (["simulate", "--out", "OUT"], "--angle-noise-arcsec", "1e9", "[0, 3600] arcsec"),
    (["simulate", "--out", "OUT"], "--angle-quantum-arcsec", "nan", "[0, 3600] arcsec"),
    (["simulate", "--out", "OUT"], "--angle-offset-ms", "-2000", "[-1000, 1000] ms"),
    (["simulate", "--out", "OUT"], "--clock-drift-ppm", "1e6", "[-100000, 100000] ppm"),
    (["simulate", "--out", "OUT"], "--level-sigma-arcsec", "-1", "[0, 36000] arcsec"),
    (["simulate", "--out", "OUT", "--stand-arcmin", "0", "0", "0"], "", "1e9", "[-600, 600] arcmin"),
    (["study", "levelling", "--out", "OUT"], "--rate-hz", "1e7", f"(0, {MAX_RATE_HZ:g}] Hz"),
    (["study", "zeros", "--out", "OUT"], "--oscillation-s", "1e9", f"(0, {MAX_SEGMENT_S:g}] s"),
    (["study", "levelling", "--out", "OUT"], "--dwell-s", "0", f"(0, {MAX_DWELL_S:g}] s"),
    (["plan"], "--rate-hz", "nan", f"(0, {MAX_RATE_HZ:g}] Hz"),
    (["plan"], "--T1-s", "-5", f"(0, {MAX_SEGMENT_S:g}] s"),
    (["plan"], "--ramp-s", "1e9", f"[0, {MAX_SEGMENT_S:g}] s"),
    (["plan"], "--max-oscillation-s", "0", f"(0, {MAX_SEGMENT_S:g}] s"),
    (["record", "--out", "OUT"], "--dwell-s", "1e9", f"(0, {MAX_DWELL_S:g}] s"),
    (["record", "--out", "OUT"], "--move-s", "nan", f"(0, {MAX_SEGMENT_S:g}] s"),
    (["run"], "--oscillation-s", "1e9", f"(0, {MAX_SEGMENT_S:g}] s"),
    (["emulate"], "--rate-hz", "1e7", f"(0, {MAX_RATE_HZ:g}] Hz"),
]


@pytest.mark.parametrize("argv, option, value, allowed", REFUSED, ids=lambda x: x if isinstance(x, str) else None)
def test_a_value_out_of_range_is_refused_before_any_work(tmp_path, capsys, argv, option, value, allowed):
    out = tmp_path / "out"
    argv = [str(out) if a == "OUT" else a for a in argv]
    with pytest.raises(SystemExit) as stopped:
        main([*argv, *([option] if option else []), value])
    assert stopped.value.code == 2
    named = f"argument {option or '--stand-arcmin'}: {value} is outside {allowed}"
    assert capsys.readouterr().err.strip().splitlines()[-1].endswith(named)
    assert not out.exists()


def test_a_word_is_refused_with_the_range(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--rate-hz", "fast"])
    assert capsys.readouterr().err.strip().endswith(f"argument --rate-hz: 'fast' is not a number; give one in "
                                                   f"(0, {MAX_RATE_HZ:g}] Hz")


def test_values_in_range_pass_as_numbers():
    from triadcal.app.cli import build_parser

    args = build_parser({"simulate"}).parse_args(["simulate", "--out", "x", "--rate-hz", "1e4", "--seed", "7",
                                                  "--stand-arcmin", "1", "-2", "0", "600", "--still-s", "0"])
    assert (args.rate_hz, args.seed, args.stand_arcmin, args.still_s) == (1e4, 7, [1.0, -2.0, 0.0, 600.0], 0.0)
