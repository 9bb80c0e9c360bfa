"""`triadcal recording DIR`: what a recording holds, and its export to the run format."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Show what a recording directory holds: status, samples, lost samples, "
                     "plugins; with --export, write it in the run format (run.csv + run.json), "
                     "also when the run was cut short by a fault or a crash.")
    p.add_argument("directory", type=Path, metavar="DIR")
    p.add_argument("--export", type=Path, metavar="CSV|DIR",
                   help="write the run file here (and its .json sidecar); a recording of several triads: "
                        "the session folder DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from triadcal.app.recording.export import aligned, aligned_run, check_export, export_recording, notes
    from triadcal.app.recording.reader import read_recording
    from triadcal.app.session.formats import RECORDING, expect

    expect(args.directory, RECORDING)
    recording = read_recording(args.directory)
    if args.export:
        check_export(args.export, args.directory, recording.fixture)
    fixture = recording.fixture
    exported = aligned(recording)
    data = aligned_run(exported)
    for line in notes(recording, exported):
        print(f"warning: {line}", file=sys.stderr)
    info = data.meta.extra["recording"]
    plugins = ", ".join(f"{name} {version}" for name, version in info["plugins"].items()) or "none recorded"
    print(f"{args.directory}: {recording.status} ({recording.message})")
    if fixture is not None:
        print(f"  a module of {len(fixture)} triads: {', '.join(fixture.serials)}")
    print(f"  {data.samples} samples over {data.duration_s:.1f} s; lost on the links: "
          f"{info['lost_angles']} angle readings, {info['lost_outputs']} samples; plugins: {plugins}")
    if args.export:
        print("  " + export_recording(args.export, recording, exported)
              + ("" if recording.complete else " (marked incomplete)"))
    return 0
