"""Writes a run to disk while it runs, in a form that survives a crash (docs/recording.md).

A recording is a directory:

    header.json    written first (then renamed into place): format, settings, plugin
                   versions, devices, profile (the trajectory; the key's name is historical)
    meta.json      the run format's sidecar (estimator.runfile), with the level reading
    events.jsonl   one JSON object a line: the trajectory's start time t0, lost samples
    angles.f64     raw angle readings, little-endian float64 rows
                   (t_host_s, lambda1, lambda2, lost, t_device_s, t_received_s)
    outputs.f64    raw module samples, rows (t_host_s, w1, w2, w3, lost, t_device_s, t_received_s);
                   a module serving several triads: w1..w3k, triad j in w(3j+1)..w(3j+3), and
                   the header's `triads` (a fixture: serials, nominal lever arms) says which
    temperature.f64 the module's temperature where it reports one (written from its first such
                   block), rows (t_host_s, temp_C, lost, t_device_s, t_received_s) on the outputs' stamps
    gyro.f64       an IMU's gyro in deg/s where it reports one (from its first such block), rows
                   (t_host_s, gx_dps, gy_dps, gz_dps, lost, t_device_s, t_received_s) on the outputs' stamps

t_host_s is the reading on the host's time base as the live run had it; t_device_s the
device's own stamp and t_received_s the host's receive time, both raw, so that the
reader can refit each device's clock map over the whole run (app.recording.reader).
    footer.json    written last: status, message, totals; its absence means incomplete

Every block is written straight to the file (unbuffered), so a killed process loses
nothing already handed over; the files are fsynced at least every `flush_interval_s`,
so a power cut loses at most that much. Readers read the whole rows (app.recording.raw_rows).
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable
from datetime import UTC, datetime
from io import FileIO
from pathlib import Path

import numpy as np

from triadcal.estimator.atomic import write_text
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.fixture_file import fixture_to_json
from triadcal.estimator.runfile import RunMeta
from triadcal.plugins.api import AngleBlock, OutputBlock

RECORDING_FORMAT = "triadcal-recording/2"
FIRST_FORMAT = "triadcal-recording/1"  # without the raw stamps: read as stamped on the host's time base
HEADER, META, EVENTS, ANGLES, OUTPUTS, FOOTER = ("header.json", "meta.json", "events.jsonl", "angles.f64",
                                                 "outputs.f64", "footer.json")
TEMPERATURE = "temperature.f64"  # optional: a file of its own, so the other files' rows are as they were
GYRO = "gyro.f64"  # optional, as the temperature
RECORDING_FILES = (HEADER, META, EVENTS, ANGLES, OUTPUTS, TEMPERATURE, GYRO, FOOTER)
RAW_STAMPS = ("t_device_s", "t_received_s")  # appended: format 1's columns keep their places
ANGLE_COLUMNS = ("t_host_s", "lambda1_rad", "lambda2_rad", "lost", *RAW_STAMPS)
TEMPERATURE_COLUMNS = ("t_host_s", "temp_C", "lost", *RAW_STAMPS)
GYRO_COLUMNS = ("t_host_s", "gx_dps", "gy_dps", "gz_dps", "lost", *RAW_STAMPS)


def output_columns(triads: int) -> tuple[str, ...]:
    """The outputs file's columns for a module sampling `triads` triads."""
    return ("t_host_s", *(f"w{k + 1}" for k in range(3 * triads)), "lost", *RAW_STAMPS)


ROW_DTYPE = np.dtype("<f8")


def _utc_now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _write_json_atomically(path: Path, doc: dict) -> None:
    write_text(path, json.dumps(doc, indent=2, default=str) + "\n")


def _jsonable(value):
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) and not isinstance(value, type) else value


class Recorder:
    """One run's recording. `start()` once, then blocks, then `finish()` (also after a fault)."""

    def __init__(self, directory, *, meta: RunMeta = RunMeta(), settings: dict | None = None,
                 plugins: dict[str, str] | None = None, flush_interval_s: float = 1.0,
                 wall_clock: Callable[[], float] = time.monotonic, one_device_clock: bool = False,
                 fixture: Fixture | None = None):
        self.directory = Path(directory)
        self.meta = meta
        self.settings = settings or {}
        self.plugins = plugins or {}
        self.flush_interval_s = flush_interval_s
        self._wall = wall_clock
        self.one_device_clock = one_device_clock  # the devices stamp on one clock: no map between them
        self.fixture = fixture  # the triads of a module serving several (AccelerometerModule.fixture)
        self._files: dict[str, FileIO] = {}
        self._last_sync = -float("inf")
        self.started = self.finished = False

    def start(self, *, devices: dict | None = None, trajectory: dict | None = None,
              level: LevelCheck | None = None) -> None:
        if self.started:
            raise RuntimeError(f"{self.directory}: recording already started")
        self.directory.mkdir(parents=True, exist_ok=True)
        if (self.directory / HEADER).exists():
            raise FileExistsError(f"{self.directory}: holds a recording already; choose a new directory")
        meta = dataclasses.replace(self.meta, level_check=level) if level is not None else self.meta
        _write_json_atomically(self.directory / META, meta.to_json())
        _write_json_atomically(self.directory / HEADER, {
            "format": RECORDING_FORMAT, "created_utc": _utc_now(), "settings": self.settings,
            "plugins": self.plugins, "devices": {k: _jsonable(v) for k, v in (devices or {}).items()},
            "profile": trajectory, "angle_columns": ANGLE_COLUMNS,
            "output_columns": output_columns(len(self.fixture) if self.fixture else 1),
            "one_device_clock": self.one_device_clock,
            **({"triads": fixture_to_json(self.fixture)} if self.fixture else {})})
        for name in (EVENTS, ANGLES, OUTPUTS):
            self._open(name)
        self.started = True
        self._sync()

    def trajectory_started(self, t0_host_s: float) -> None:
        # The event's name is the one recordings already carry ("profile": the trajectory).
        self._event({"event": "profile_started", "t0_host_s": float(t0_host_s)})

    def write_angles(self, block: AngleBlock) -> None:
        self._rows(ANGLES, block.t_s, block.angles_rad, block.lost, "angles", block.t_device_s, block.t_received_s)

    def write_outputs(self, block: OutputBlock) -> None:
        self._rows(OUTPUTS, block.t_s, block.outputs, block.lost, "outputs", block.t_device_s, block.t_received_s)
        for name, values, stream in ((TEMPERATURE, block.temp_C, "temperature"), (GYRO, block.gyro_dps, "gyro")):
            if values is not None and len(block.t_s):
                if name not in self._files:
                    self._open(name)
                self._rows(name, block.t_s, np.asarray(values, float).reshape(len(block.t_s), -1), 0, stream,
                           block.t_device_s, block.t_received_s)

    def finish(self, *, status: str, message: str, totals=None) -> Path:
        """Close the files and write the footer; returns the directory. Safe after a failed start."""
        if not self.started:
            self.start()
        if not self.finished:
            self._sync()
            for f in self._files.values():
                f.close()
            _write_json_atomically(self.directory / FOOTER, {
                "complete": status == "complete", "status": status, "message": message,
                "ended_utc": _utc_now(), "totals": _jsonable(totals)})
            self.finished = True
        return self.directory

    def _open(self, name: str) -> None:
        self._files[name] = open(self.directory / name, "ab", buffering=0)  # unbuffered: see the docstring

    def _rows(self, name: str, t, values, lost: int, stream: str, t_device, t_received) -> None:
        if not self.started or self.finished:
            raise RuntimeError(f"{self.directory}: recording not running")
        n = len(t)
        if n == 0:
            if lost:
                self._event({"event": "lost", "stream": stream, "count": int(lost)})
            return
        width = values.shape[1]
        rows = np.empty((n, width + 4), ROW_DTYPE)
        rows[:, 0] = t
        rows[:, 1:width + 1] = values
        rows[:, width + 1] = 0.0
        rows[0, width + 1] = lost
        # A device on the host's time base (no clock of its own) has its host time as both stamps.
        rows[:, width + 2] = t if t_device is None else t_device
        rows[:, width + 3] = t if t_received is None else t_received
        self._files[name].write(rows.tobytes())
        self._maybe_sync()

    def _event(self, doc: dict) -> None:
        self._files[EVENTS].write((json.dumps(doc) + "\n").encode())
        self._maybe_sync()

    def _maybe_sync(self) -> None:
        if self._wall() - self._last_sync >= self.flush_interval_s:
            self._sync()

    def _sync(self) -> None:
        for f in self._files.values():
            os.fsync(f.fileno())
        self._last_sync = self._wall()
