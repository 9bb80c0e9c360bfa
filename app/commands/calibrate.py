"""`triadcal calibrate`: run one method on a run file, print the result table, write the result JSON."""
from __future__ import annotations

from pathlib import Path

from triadcal.app.cli import CliError
from triadcal.estimator.dwell import CalibrationInputError, describe
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.runfile import read_run
from triadcal.estimator.tables import result_table


def _static(run, options):
    from triadcal.estimator.static import calibrate_static
    return calibrate_static(run, **options)


def _scalar(run, options):
    from triadcal.estimator.scalar import calibrate_scalar
    return calibrate_scalar(run, **options)


def _dynamic(run, options):
    from triadcal.estimator.dynamic import DynamicOptions, TimingError, calibrate_dynamic
    try:
        return calibrate_dynamic(run, DynamicOptions(nonlinearity=options.get("nonlinearity", False),
                                                     angle_offset_ms=options.get("angle_offset_ms") or 0.0),
                                 track_csv=options.get("track"))
    except TimingError as exc:
        raise CalibrationInputError(str(exc)) from None


# method name -> runner(run, options); options hold only what the user set on the command line.
METHODS = {"static": _static, "scalar": _scalar, "dynamic": _dynamic}

# Dwell-detection options of the static and scalar methods: (flag, keyword, type, help).
DWELL_OPTIONS = (
    ("--min-dwell-s", "min_dwell_s", float, "shortest dwell kept (default 5 s)"),
    ("--settle-s", "settle_s", float, "time dropped after each move, with angle readings (default 1 s)"),
    ("--tolerance-deg", "tolerance_deg", float, "how still the angle readings must be (default 0.01 deg)"),
    ("--init-still-s", "init_still_s", float, "initial still period that sets the threshold, without angle "
                                              "readings (default 30 s)"),
    ("--window-samples", "window_samples", int, "moving-variance window, without angle readings (default 101)"),
    ("--threshold-multiplier", "threshold_multiplier", float,
     "still threshold in multiples of the initial variance (scalar default: sweep 2..10)"),
    ("--trim-s", "trim_s", float, "time dropped at both ends of each dwell, without angle readings "
                                  "(default 1 s; imu_tk: 0)"),
    ("--first-samples", "first_samples", int, "use only the first N samples of each dwell"),
)
SCALAR_ONLY = ("detector", "init_still_s", "window_samples", "threshold_multiplier", "trim_s")


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="estimate the triad's errors from a run file",
                       description="Run the static, scalar or dynamic method on RUN.csv (with its JSON sidecar), "
                                   "print value ± sigma, unit and the deviation from nominal, and write the "
                                   "result JSON with -o.")
    p.add_argument("run_csv", type=Path, metavar="RUN.csv")
    p.add_argument("--method", required=True, choices=sorted(METHODS))
    p.add_argument("-o", "--output", type=Path, metavar="result.json", help="write the result here")
    g = p.add_argument_group("dwell detection (static and scalar)")
    for flag, dest, kind, text in DWELL_OPTIONS:
        g.add_argument(flag, dest=dest, type=kind, help=text)
    g.add_argument("--detector", choices=("auto", "angles", "signal"),
                   help="scalar: find dwells from the angle readings or from the outputs alone (default auto)")
    g = p.add_argument_group("dynamic method")
    g.add_argument("--track", "--history", dest="track", type=Path, metavar="track.csv",
                   help="write the estimate track: value and sigma of every parameter per filter step "
                        "(--history is the old name)")
    g.add_argument("--nonlinearity", action="store_true",
                   help="also estimate the nonlinearity / cross-coupling K_ij (1/g): 9 more parameters")
    g.add_argument("--angle-offset-ms", type=float,
                   help="the offset the filter starts from (METHOD.md 9), when it is known to be large")
    p.set_defaults(func=run)


def _options(args) -> dict:
    options = {}
    for flag, dest, _, _ in DWELL_OPTIONS:
        value = getattr(args, dest, None)
        if value is not None:
            if dest == "first_samples" and value < 2:
                raise CliError(f"{flag} must be at least 2, got {value:g}")
            if value < 0 or (value == 0 and dest != "trim_s"):
                raise CliError(f"{flag} must be {'zero or ' if dest == 'trim_s' else ''}positive, got {value:g}")
            options[dest] = value
    if getattr(args, "detector", None) is not None:
        options["detector"] = args.detector
    if args.method == "static":
        for key in SCALAR_ONLY:
            if options.pop(key, None) is not None:
                raise CliError(f"--{key.replace('_', '-')} applies to the scalar method only: "
                               "the static method finds its dwells from the angle readings")
    return options


def run(args) -> int:
    options = _options(args)
    if args.method == "dynamic":
        if options:
            raise CliError("the dwell-detection options apply to the static and scalar methods only")
        options["track"] = args.track
        options["nonlinearity"] = args.nonlinearity
        options["angle_offset_ms"] = args.angle_offset_ms
    elif args.angle_offset_ms is not None:
        raise CliError("--angle-offset-ms applies to the dynamic method only")
    elif args.track is not None:
        raise CliError("--track applies to the dynamic method only")
    elif args.nonlinearity:
        raise CliError("--nonlinearity applies to the dynamic method only")
    run_data = read_run(args.run_csv)
    try:
        result = METHODS[args.method](run_data, options)
    except CalibrationInputError as exc:
        raise CliError(f"{args.run_csv.name}: {exc}") from None
    if isinstance(result.extra.get("dwells"), list):
        print(describe(result.extra["dwells"]))
    print(result_table(result, Nominal.from_meta(run_data.meta)))
    if "budget" in result.extra:
        from triadcal.estimator.budget import MethodicalBudget
        print(MethodicalBudget.from_json(result.extra["budget"]).format())
    if args.track is not None:
        print(f"wrote {args.track}")
    if args.output:
        result.save(args.output)
        print(f"wrote {args.output}")
    return 0
