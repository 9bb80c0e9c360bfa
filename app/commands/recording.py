"""`triadcal recording DIR`: what a recording holds, and its export to the run format."""
from __future__ import annotations

from pathlib import Path

from triadcal.app.cli import CliError


def register(sub) -> None:
    p = sub.add_parser("recording", help="show a run recording (also one cut short) and export it as a run file",
                       description="Show what a recording directory holds: status, samples, lost samples, "
                                   "plugins; with --export, write it in the run format (run.csv + run.json), "
                                   "also when the run was cut short by a fault or a crash.")
    p.add_argument("directory", type=Path, metavar="DIR")
    p.add_argument("--export", type=Path, metavar="CSV", help="write the run file here (and its .json sidecar)")
    p.set_defaults(func=run)


def run(args) -> int:
    from triadcal.app.recording.reader import RecordingError, read_recording, recording_to_run
    from triadcal.app.recording.recorder import RECORDING_FILES
    from triadcal.estimator.runfile import check_run_output, write_run

    if args.export:
        check_run_output(args.export, inputs=[args.directory / name for name in RECORDING_FILES], what="--export")
    try:
        recording = read_recording(args.directory)
        data = recording_to_run(recording)
    except RecordingError as exc:
        raise CliError(str(exc)) from None
    info = data.meta.extra["recording"]
    plugins = ", ".join(f"{name} {version}" for name, version in info["plugins"].items()) or "none recorded"
    print(f"{args.directory}: {recording.status} ({recording.message})")
    print(f"  {data.samples} samples over {data.duration_s:.1f} s; lost on the links: "
          f"{info['lost_angles']} angle readings, {info['lost_outputs']} samples; plugins: {plugins}")
    if args.export:
        write_run(args.export, data)
        print(f"  wrote {args.export} and {args.export.with_suffix('.json')}"
              + ("" if recording.complete else " (marked incomplete)"))
    return 0
