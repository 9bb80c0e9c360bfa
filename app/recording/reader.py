"""Reads a recording back, complete or cut short by a crash, and exports it to the run format.

A run's time base is the module's own clock: each device's clock map is refitted over the
whole recording from its raw stamps (plugins.clock_map), the outputs keep their device
stamps, and the angle readings go through stand clock -> host -> module clock. What the
fits cannot know (the two links' smallest latencies differ) is the filter's offset_ms.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from triadcal.app.acquisition.stamps import StampChecker, StampCounts
from triadcal.app.acquisition.stream import AcquisitionStream, Chunk
from triadcal.estimator.errors import InputError
from triadcal.estimator.gyro.run_writer import DPS_SPEC
from triadcal.estimator.gyro.runfile import GyroRun, write_gyro_run
from triadcal.estimator.jsonfile import parse_json, read_json
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.fixture_file import fixture_from_json
from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_meta, write_run
from triadcal.estimator.trajectory import STATIC_PLAN_KEY, StaticPlan
from triadcal.plugins.api import AngleBlock, OutputBlock
from triadcal.plugins.clock_map import fit_clock_map

from .raw_rows import read_rows
from .recorder import (
    ANGLE_COLUMNS,
    ANGLES,
    EVENTS,
    FIRST_FORMAT,
    FOOTER,
    GYRO,
    GYRO_COLUMNS,
    HEADER,
    META,
    OUTPUTS,
    RECORDING_FORMAT,
    ROW_DTYPE,
    TEMPERATURE,
    TEMPERATURE_COLUMNS,
    output_columns,
)


class RecordingError(InputError):
    """A recording that cannot be read; the message names the directory or file and the defect."""


@dataclass(frozen=True)
class Recording:
    directory: Path
    header: dict
    meta: RunMeta
    angles: np.ndarray  # raw rows (t_host_s, lambda1, lambda2, lost, t_device_s, t_received_s)
    outputs: np.ndarray  # raw rows (t_host_s, w1, w2, w3 (.. w3k), lost, t_device_s, t_received_s)
    t0_host_s: float | None  # start of the trajectory, None if the run never got there
    footer: dict | None  # None: the recording was cut short
    lost_events: dict
    fixture: Fixture | None = None  # the triads of a module serving several (a session)
    ignored: tuple[str, ...] = ()  # a line a file: bytes of it that hold no whole reading
    temperature: np.ndarray | None = None  # raw rows (t_host_s, temp_C, lost, t_device_s, t_received_s)
    gyro: np.ndarray | None = None  # raw rows (t_host_s, gx_dps, gy_dps, gz_dps, lost, t_device_s, t_received_s)

    @property
    def complete(self) -> bool:
        return bool(self.footer and self.footer.get("complete"))

    @property
    def status(self) -> str:
        return self.footer["status"] if self.footer else "interrupted"

    @property
    def message(self) -> str:
        return self.footer["message"] if self.footer else "the recording ends without a footer (the process died)"


def _rows(path: Path, width: int, raw_stamps: bool, ignored: list[str]) -> np.ndarray:
    """The file's whole rows, `width` columns wide (what else it holds is said in `ignored`);
    format 1's (without the raw stamps) get its host time as both, as a device on the host's
    time base has."""
    stored = width if raw_stamps else width - 2
    if not path.exists():
        return np.empty((0, width))
    read = read_rows(path, stored, lost_column=width - 3, dtype=ROW_DTYPE)
    if read.ignored:
        ignored.append(read.ignored)
    rows = read.rows
    return rows if raw_stamps else np.column_stack([rows, rows[:, 0], rows[:, 0]])


def _json(path: Path) -> dict:
    doc = read_json(path, RecordingError, missing="missing; not a recording directory")
    if not isinstance(doc, dict):
        raise RecordingError(f"{path}: must hold a JSON object")
    return doc


def _events(path: Path):
    t0, lost = None, {"angles": 0, "outputs": 0}
    if not path.exists():
        return t0, lost
    for line in path.read_text().splitlines():
        try:
            event = parse_json(line)
        except ValueError:
            continue  # a torn last line, or a damaged one
        if event.get("event") == "profile_started":  # the trajectory's start (historical name)
            t0 = float(event["t0_host_s"])
        elif event.get("event") == "lost":
            lost[event["stream"]] += int(event["count"])
    return t0, lost


def read_recording(directory) -> Recording:
    directory = Path(directory)
    header = _json(directory / HEADER)
    if header.get("format") not in (RECORDING_FORMAT, FIRST_FORMAT):
        raise RecordingError(f"{directory / HEADER}: key 'format' is {header.get('format')!r}, "
                             f"expected {RECORDING_FORMAT!r} (or {FIRST_FORMAT!r})")
    raw_stamps = header["format"] == RECORDING_FORMAT
    try:
        meta = read_meta(directory / META)
    except RunFileError as exc:
        raise RecordingError(f"{directory}: {exc}") from None
    footer = _json(directory / FOOTER) if (directory / FOOTER).exists() else None
    t0, lost = _events(directory / EVENTS)
    try:
        fixture = fixture_from_json(header["triads"], f"{directory / HEADER}: key 'triads'") \
            if "triads" in header else None
    except RunFileError as exc:
        raise RecordingError(str(exc)) from None
    width = len(output_columns(len(fixture) if fixture else 1))
    ignored: list[str] = []
    angles = _rows(directory / ANGLES, len(ANGLE_COLUMNS), raw_stamps, ignored)
    outputs = _rows(directory / OUTPUTS, width, raw_stamps, ignored)
    temperature, gyro = (_rows(directory / name, len(columns), raw_stamps, ignored)
                         if (directory / name).exists() else None
                         for name, columns in ((TEMPERATURE, TEMPERATURE_COLUMNS), (GYRO, GYRO_COLUMNS)))
    return Recording(directory, header, meta, angles, outputs, t0, footer, lost, fixture, tuple(ignored), temperature,
                     gyro)


def checked_stamps(rows: np.ndarray, lost_column: int) -> tuple[np.ndarray, StampCounts]:
    """Raw rows with their device stamps checked (app.acquisition.stamps, as the live stream
    checks its own): repaired where they can be, the rows that cannot dropped."""
    t_device, t_received = rows[:, -2], rows[:, -1]
    independent = bool(np.any(t_device != t_received))  # a device with a clock of its own
    checker = StampChecker(rows.shape[1])
    parts = [checker.feed(t_device, rows, rows[:, lost_column], t_received if independent else None),
             checker.finish()]
    checked = np.vstack([part[1] for part in parts])
    checked[:, -2] = np.concatenate([part[0] for part in parts])
    if not independent:  # the recorder's rule for such a device: its host time in both
        checked[:, -1] = checked[:, -2]
    return checked, checker.counts


def on_module_time(recording: Recording, a: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float | None]:
    """(angle times, output times, trajectory start) of the raw rows a and w on the module's
    clock, through each device's clock map fitted over the whole recording; the stand's own
    stamps where the header says both stamp on one clock."""
    module = fit_clock_map(w[:, -2], w[:, -1])
    t0 = None if recording.t0_host_s is None else float(module.to_device(recording.t0_host_s))
    if recording.header.get("one_device_clock"):
        return a[:, -2], w[:, -2], t0
    stand = fit_clock_map(a[:, -2], a[:, -1])
    return module.to_device(stand.to_host(a[:, -2])), w[:, -2], t0


def recording_to_run(recording: Recording) -> RunData:
    """The aligned run (t from the trajectory's start on the module's clock, the angles
    interpolated to the sample times), through the same stream as the live acquisition.
    Its meta says whether it is complete."""
    return recording_to_imu(recording).run


def recording_to_imu(recording: Recording) -> GyroRun:
    """The aligned run and, where the module reported one, its gyro in deg/s (DPS_SPEC) on the same samples."""
    if recording.fixture is not None:
        raise RecordingError(f"{recording.directory}: holds {len(recording.fixture)} triads "
                             f"({', '.join(recording.fixture.serials)}); export it as a session folder "
                             f"(triadcal recording DIR --export SESSION) and open or calibrate that")
    run, gyro = _aligned(recording, 3)
    return GyroRun(run, gyro, None if gyro is None else DPS_SPEC)


def recording_to_session(recording: Recording) -> dict[str, RunData]:
    """Each triad's aligned run of a module serving several (serial -> run, in the fixture's
    order): one time base and one set of angle readings, each triad its own outputs and
    nominal lever arm (the session format, estimator.multi.session)."""
    fixture = recording.fixture
    if fixture is None:
        raise RecordingError(f"{recording.directory}: holds one triad; export it as a run file")
    whole = _aligned(recording, 3 * len(fixture))[0]
    columns = fixture.output_slices()
    return {serial: RunData(whole.t, whole.angles_rad, whole.outputs[:, columns[serial]],
                            replace(whole.meta, R_nominal_mm=R_mm))
            for serial, R_mm in zip(fixture.serials, fixture.R_nominal_mm)}


def _aligned(recording: Recording, columns: int) -> tuple[RunData, np.ndarray | None]:
    """The aligned run and the gyro (n, 3) aligned with it, or None."""
    if len(recording.outputs) == 0 or len(recording.angles) == 0:
        raise RecordingError(f"{recording.directory}: no samples recorded ({recording.message})")
    a, angle_stamps = checked_stamps(recording.angles, 3)
    w, output_stamps = checked_stamps(recording.outputs, columns + 1)
    if len(w) == 0 or len(a) == 0:
        raise RecordingError(f"{recording.directory}: no reading with a time stamp to keep")
    t_angles, t_outputs, t0 = on_module_time(recording, a, w)
    t0 = t0 if t0 is not None else float(t_outputs[0])
    trajectory = recording.header.get("profile")  # the header's key for the trajectory (historical)
    duration = (trajectory or {}).get("duration_s", np.inf)
    stream = AcquisitionStream(t0, end_s=duration, unit=recording.meta.output_unit, columns=columns)
    chunks: list[Chunk] = []
    stream.subscribe(chunks.append)
    stream.feed_angles(AngleBlock(t_angles, a[:, 1:3], int(a[:, 3].sum())))
    stream.feed_outputs(OutputBlock(t_outputs, w[:, 1:columns + 1], recording.meta.output_unit,
                                    int(w[:, columns + 1].sum()), temp_C=_at_outputs(recording.temperature, t_outputs),
                                    gyro_dps=_at_outputs(recording.gyro, t_outputs)))
    totals = stream.finish()
    angle_stamps.add(totals.stamps["angles"])
    output_stamps.add(totals.stamps["outputs"])
    if not chunks:
        raise RecordingError(f"{recording.directory}: no sample lies within the angle readings")
    t = np.concatenate([c.t_s for c in chunks])
    angles = np.vstack([c.angles_rad for c in chunks])
    outputs = np.vstack([c.outputs for c in chunks])
    temp = None if any(c.temp_C is None for c in chunks) else np.concatenate([c.temp_C for c in chunks])
    rates = [c.gyro_dps for c in chunks if c.gyro_dps is not None]
    gyro = np.vstack(rates) if len(rates) == len(chunks) else None
    info = {"complete": recording.complete, "status": recording.status, "message": recording.message,
            "plugins": recording.header.get("plugins", {}), "settings": recording.header.get("settings", {}),
            "devices": recording.header.get("devices", {}), "profile": trajectory,
            "lost_angles": totals.lost_angles + recording.lost_events["angles"],
            "lost_outputs": totals.lost_outputs + recording.lost_events["outputs"],
            "unpaired_samples": totals.unpaired,
            "repaired_stamps": {stream: dict(counts.repaired) for stream, counts
                                in (("angles", angle_stamps), ("outputs", output_stamps)) if counts.repaired},
            "ignored_bytes": list(recording.ignored)}
    extra = {**recording.meta.extra, "recording": info}
    if isinstance(trajectory, dict) and trajectory.get("type") == StaticPlan.__name__:
        extra[STATIC_PLAN_KEY] = {k: trajectory.get(k) for k in ("dwell_s", "move_s")}
    dropped = {stream: dict(counts.dropped) for stream, counts
               in (("angles", angle_stamps), ("outputs", output_stamps)) if counts.dropped}
    meta = replace(recording.meta, extra=extra, dropped_samples=dropped)
    return RunData(t, angles, outputs, meta, temp), gyro


def _at_outputs(raw: np.ndarray | None, t_outputs: np.ndarray) -> np.ndarray | None:
    """An optional file's values (the temperature (n,), the gyro (n, 3)) at the output samples' module
    times (its rows carry the outputs' stamps, checked as theirs are), or None when it has none."""
    if raw is None:
        return None
    width = raw.shape[1] - 4   # beside t_host_s, lost, t_device_s, t_received_s
    rows, _ = checked_stamps(raw, width + 1)
    if not len(rows):
        return None
    values = np.column_stack([np.interp(t_outputs, rows[:, -2], rows[:, 1 + k]) for k in range(width)])
    return values[:, 0] if width == 1 else values


def export_run(directory, csv_path) -> RunData:
    """Write the recording in the run format of METHOD.md (csv_path and its .json sidecar)."""
    imu = recording_to_imu(read_recording(directory))
    write_imu_run(csv_path, imu)
    return imu.run


def write_imu_run(csv_path, imu: GyroRun) -> None:
    """The run format, with the gyro's columns and block where the module reported a gyro."""
    if imu.gyro is None:
        write_run(csv_path, imu.run)
    else:
        write_gyro_run(csv_path, imu)
