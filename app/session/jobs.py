"""The jobs on the session's devices, Qt-free: each runs in a worker thread and reports to
a JobListener (app.session.job_listener).

On real-time devices a job waits between reads in its own thread; in instant mode the
simulated devices move their manual clock on every read, so a job never waits at all.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from triadcal.app.acquisition.interpolate import AngleTrack
from triadcal.app.acquisition.stream import Chunk
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.trajectory import STATIC_PLAN_KEY, StaticPlan, Trajectory
from triadcal.plugins.api import AccelerometerModule, DeviceError, StandState

from .devices import ConnectedDevices
from .job_listener import JobAborted, JobListener, check_abort
from .runner import ProcedureRunner, RunOutcome, RunStatus
from .stream_timing import StreamCheck, StreamTiming, nominal_rate_hz, stream_timing

POLL_S = 0.02  # real-time pace between reads
SETTLE_TIMEOUT_S = 120.0


def _wait_for_next_read(devices: ConnectedDevices) -> None:
    if not devices.context.instant:
        time.sleep(POLL_S)


def _check_stop(devices: ConnectedDevices, listener: JobListener) -> None:
    try:
        check_abort(listener)
    except JobAborted:
        devices.stand.stop()
        raise


def stream_check(devices: ConnectedDevices, seconds: float, K_nominal, listener: JobListener) -> StreamCheck:
    """Record both streams for `seconds` with the stand at rest."""
    module, stand, clock = devices.module, devices.stand, devices.context.clock
    module.start()
    module.read_outputs(), stand.read_angles()  # drop what queued before the check
    start = clock.now()
    display = _Display(listener, start)
    t_out, w_out, t_ang, lost = [], [], [], 0
    raw: dict[str, list] = {"outputs": [], "angles": []}  # (device stamps, receive times, lost) per block
    while clock.now() - start < seconds:
        _check_stop(devices, listener)
        block = module.read_outputs()
        angles = stand.read_angles()
        lost += block.lost + angles.lost
        t_out.append(block.t_s), w_out.append(block.outputs), t_ang.append(angles.t_s)
        for name, b in (("outputs", block), ("angles", angles)):
            raw[name].append((b.t_s if b.t_device_s is None else b.t_device_s,
                              b.t_s if b.t_received_s is None else b.t_received_s, b.lost))
        display.feed(block, angles)
        listener.on_progress(clock.now() - start, seconds)
        _wait_for_next_read(devices)
    t = np.concatenate(t_out) if t_out else np.empty(0)
    w = np.vstack(w_out) if w_out else np.empty((0, 3))
    ta = np.concatenate(t_ang) if t_ang else np.empty(0)
    rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 0.0
    angle_rate = (len(ta) - 1) / (ta[-1] - ta[0]) if len(ta) > 1 and ta[-1] > ta[0] else 0.0
    noise = tuple(float(x) for x in (w.std(axis=0) / np.asarray(K_nominal) * 1e3)) if len(w) > 1 else (0.0,) * 3
    return StreamCheck(seconds, len(t), len(ta), float(rate), float(angle_rate), noise, lost,
                       _timing(raw["outputs"], module.sample_rate_hz), _timing(raw["angles"], None))


def _timing(blocks, nominal_hz: float | None) -> StreamTiming | None:
    """A stream's timing from its blocks' raw stamps; the nominal rate, if not given, from the
    readings' spacing on the device's clock. None with fewer than two readings."""
    t_device = np.concatenate([b[0] for b in blocks]) if blocks else np.empty(0)
    if len(t_device) < 2:
        return None
    t_received = np.concatenate([b[1] for b in blocks])
    lost = sum(b[2] for b in blocks[1:])  # what the first block lost came before the check
    nominal = nominal_hz if nominal_hz else nominal_rate_hz(t_device)
    return stream_timing(t_device, t_received, lost, nominal) if nominal > 0 else None


class _Display:
    """What a check or a move shows live: samples inside the angle readings, with the
    angles interpolated there (app.acquisition's AngleTrack). Samples past the newest
    reading wait for the next one, so the display never shows a held angle and a jump."""

    def __init__(self, listener: JobListener, start_s: float):
        self.listener, self.start_s = listener, start_s
        self.track = AngleTrack()
        self._t, self._w = np.empty(0), np.empty((0, 3))

    def feed(self, block, angles) -> None:
        self.track.push(angles.t_s, angles.angles_rad)
        t, w = np.concatenate([self._t, block.t_s]), np.vstack([self._w, block.outputs])
        ready = (t >= self.track.first_s) & (t <= self.track.last_s)
        self._t, self._w = t[t > self.track.last_s], w[t > self.track.last_s]
        if ready.any():
            self.listener.on_samples(t[ready] - self.start_s, self.track.at(t[ready]), w[ready])
            self.track.forget_before(float(t[ready][-1]))


def move_and_settle(devices: ConnectedDevices, lambda1_rad: float, lambda2_rad: float,
                    listener: JobListener) -> tuple[float, float]:
    """Command a move and wait until the stand holds still; returns its angles (rad).
    The streams go to the listener meanwhile, so the live plots show the move."""
    stand, module, clock = devices.stand, devices.module, devices.context.clock
    module.start()
    module.read_outputs(), stand.read_angles()
    stand.move_to(lambda1_rad, lambda2_rad)
    start = clock.now()
    display = _Display(listener, start)
    listener.on_message(f"moving the stand to lambda1 = {math.degrees(lambda1_rad):.1f} deg, "
                        f"lambda2 = {math.degrees(lambda2_rad):.1f} deg")
    while True:
        _check_stop(devices, listener)
        display.feed(module.read_outputs(), stand.read_angles())
        status = stand.status()
        if status.state == StandState.FAULT:
            raise DeviceError(f"stand fault: {status.fault}")
        if status.state == StandState.IDLE:
            return status.angles_rad
        if clock.now() - start > SETTLE_TIMEOUT_S:
            stand.stop()
            raise DeviceError(f"the stand did not reach its position within {SETTLE_TIMEOUT_S:.0f} s")
        _wait_for_next_read(devices)


def run_trajectory(devices: ConnectedDevices, module: AccelerometerModule, trajectory: Trajectory,
                   level_check: LevelCheck | None, listener: JobListener, on_chunk: Callable[[Chunk], None],
                   label: str, recorder=None) -> RunOutcome:
    """`trajectory` on the connected stand with `module` through the procedure runner
    (app.session.runner), every aligned chunk to on_chunk and its progress to the listener;
    the outcome of a complete run. An abort raises JobAborted, an incomplete run a DeviceError
    with the runner's message (and the recording's folder said first)."""
    runner = ProcedureRunner(devices.stand, module, trajectory, clock=devices.context.clock,
                             recorder=recorder, level_check=level_check, abort=listener.abort_event)

    def chunk_seen(chunk: Chunk) -> None:
        listener.hold_while_paused()  # the runner waits here meanwhile; the stand runs on, the links queue
        on_chunk(chunk)
        listener.on_progress(min(float(chunk.t_s[-1]), trajectory.duration_s), trajectory.duration_s)

    runner.subscribe(chunk_seen)
    outcome = runner.run()
    if outcome.recording is not None:
        listener.on_message(f"{label}: recorded in {outcome.recording}")
    if outcome.status == RunStatus.ABORTED:
        raise JobAborted()
    if not outcome.complete:
        raise DeviceError(f"{label}: {outcome.message}")
    return outcome


def acquire_trajectory(devices: ConnectedDevices, trajectory: Trajectory, meta: RunMeta, listener: JobListener,
                       estimator=None, label: str = "run", recorder=None) -> RunData:
    """Run `trajectory` (run_trajectory) while the listener gets every aligned chunk and
    `estimator.update` (a live DynamicCalibrator) sees it too; `recorder`
    (app.recording.recorder.Recorder) writes the raw streams to disk meanwhile.
    Times in the result start at the trajectory's start."""
    chunks = []

    def on_chunk(chunk: Chunk) -> None:
        chunks.append(chunk)
        listener.on_samples(chunk.t_s, chunk.angles_rad, chunk.outputs)
        if estimator is not None:
            snapshot = estimator.update(chunk.t_s, chunk.angles_rad, chunk.outputs)
            if snapshot is not None:
                listener.on_estimate(snapshot)

    listener.on_message(f"{label}: moving to the start, then a trajectory of {trajectory.duration_s:.0f} s")
    outcome = run_trajectory(devices, devices.module, trajectory, meta.level_check, listener, on_chunk, label,
                             recorder)
    lost = outcome.lost_angles + outcome.lost_outputs
    listener.on_message(f"{label}: {outcome.message}; {outcome.samples} samples"
                        + (f", {lost} lost on the links" if lost else ""))
    extra = dict(meta.extra, lost_samples=lost, devices=devices.describe())
    if isinstance(trajectory, StaticPlan):
        extra[STATIC_PLAN_KEY] = trajectory.sidecar_entry()
    meta = RunMeta(meta.R_nominal_mm, meta.K_nominal_mV_per_g, meta.W0_nominal_mV, meta.g_mps2,
                   meta.level_check, devices.module.unit, extra)
    return RunData(np.concatenate([c.t_s for c in chunks]), np.vstack([c.angles_rad for c in chunks]),
                   np.vstack([c.outputs for c in chunks]), meta)
