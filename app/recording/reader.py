"""Reads a recording back, complete or cut short by a crash, and exports it to the run format."""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from triadcal.app.acquisition.stream import AcquisitionStream
from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_meta, write_run
from triadcal.estimator.trajectory import STATIC_PLAN_KEY, StaticPlan
from triadcal.plugins.api import AngleBlock, OutputBlock

from .recorder import (
    ANGLE_COLUMNS,
    ANGLES,
    EVENTS,
    FOOTER,
    HEADER,
    META,
    OUTPUT_COLUMNS,
    OUTPUTS,
    RECORDING_FORMAT,
    ROW_DTYPE,
)


class RecordingError(ValueError):
    """A recording that cannot be read; the message names the directory or file and the defect."""


@dataclass(frozen=True)
class Recording:
    directory: Path
    header: dict
    meta: RunMeta
    angles: np.ndarray  # raw rows (t_host_s, lambda1, lambda2, lost)
    outputs: np.ndarray  # raw rows (t_host_s, w1, w2, w3, lost)
    t0_host_s: float | None  # start of the trajectory, None if the run never got there
    footer: dict | None  # None: the recording was cut short
    lost_events: dict

    @property
    def complete(self) -> bool:
        return bool(self.footer and self.footer.get("complete"))

    @property
    def status(self) -> str:
        return self.footer["status"] if self.footer else "interrupted"

    @property
    def message(self) -> str:
        return self.footer["message"] if self.footer else "the recording ends without a footer (the process died)"


def _rows(path: Path, width: int) -> np.ndarray:
    if not path.exists():
        return np.empty((0, width))
    raw = path.read_bytes()
    row_bytes = width * ROW_DTYPE.itemsize
    whole = len(raw) // row_bytes * row_bytes  # a torn last row is dropped
    return np.frombuffer(raw[:whole], ROW_DTYPE).reshape(-1, width).astype(float)


def _json(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise RecordingError(f"{path}: missing; not a recording directory") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise RecordingError(f"{path}: must hold a JSON object")
    return doc


def _events(path: Path):
    t0, lost = None, {"angles": 0, "outputs": 0}
    if not path.exists():
        return t0, lost
    for line in path.read_text().splitlines():
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            continue  # a torn last line
        if event.get("event") == "profile_started":  # the trajectory's start (historical name)
            t0 = float(event["t0_host_s"])
        elif event.get("event") == "lost":
            lost[event["stream"]] += int(event["count"])
    return t0, lost


def read_recording(directory) -> Recording:
    directory = Path(directory)
    header = _json(directory / HEADER)
    if header.get("format") != RECORDING_FORMAT:
        raise RecordingError(f"{directory / HEADER}: key 'format' is {header.get('format')!r}, "
                             f"expected {RECORDING_FORMAT!r}")
    try:
        meta = read_meta(directory / META)
    except RunFileError as exc:
        raise RecordingError(f"{directory}: {exc}") from None
    footer = _json(directory / FOOTER) if (directory / FOOTER).exists() else None
    t0, lost = _events(directory / EVENTS)
    return Recording(directory, header, meta, _rows(directory / ANGLES, len(ANGLE_COLUMNS)),
                     _rows(directory / OUTPUTS, len(OUTPUT_COLUMNS)), t0, footer, lost)


def recording_to_run(recording: Recording) -> RunData:
    """The aligned run (angles interpolated to the sample times, t from the trajectory's start),
    through the same stream as the live acquisition. Its meta says whether it is complete."""
    if len(recording.outputs) == 0 or len(recording.angles) == 0:
        raise RecordingError(f"{recording.directory}: no samples recorded ({recording.message})")
    t0 = recording.t0_host_s if recording.t0_host_s is not None else float(recording.outputs[0, 0])
    trajectory = recording.header.get("profile")  # the header's key for the trajectory (historical)
    duration = (trajectory or {}).get("duration_s", np.inf)
    stream = AcquisitionStream(t0, end_s=duration, unit=recording.meta.output_unit)
    a, w = recording.angles, recording.outputs
    chunks = stream.feed_angles(AngleBlock(a[:, 0], a[:, 1:3], int(a[:, 3].sum())))
    chunks += stream.feed_outputs(OutputBlock(w[:, 0], w[:, 1:4], recording.meta.output_unit, int(w[:, 4].sum())))
    totals = stream.finish()
    if not chunks:
        raise RecordingError(f"{recording.directory}: no sample lies within the angle readings")
    t = np.concatenate([c.t_s for c in chunks])
    angles = np.vstack([c.angles_rad for c in chunks])
    outputs = np.vstack([c.outputs for c in chunks])
    info = {"complete": recording.complete, "status": recording.status, "message": recording.message,
            "plugins": recording.header.get("plugins", {}), "settings": recording.header.get("settings", {}),
            "devices": recording.header.get("devices", {}), "profile": trajectory,
            "lost_angles": totals.lost_angles + recording.lost_events["angles"],
            "lost_outputs": totals.lost_outputs + recording.lost_events["outputs"],
            "unpaired_samples": totals.unpaired}
    extra = {**recording.meta.extra, "recording": info}
    if isinstance(trajectory, dict) and trajectory.get("type") == StaticPlan.__name__:
        extra[STATIC_PLAN_KEY] = {k: trajectory.get(k) for k in ("dwell_s", "move_s")}
    meta = replace(recording.meta, extra=extra)
    return RunData(t, angles, outputs, meta)


def export_run(directory, csv_path) -> RunData:
    """Write the recording in the run format of METHOD.md (csv_path and its .json sidecar)."""
    run = recording_to_run(read_recording(directory))
    write_run(csv_path, run)
    return run
