"""GUI responsiveness: event-loop latency during a live 1 kHz run, and the live plots' redraw rate.

    .venv/bin/python benchmarks/gui_responsiveness.py [--oscillation-s 30] [--frames 150]
    .venv/bin/python benchmarks/gui_responsiveness.py --modules 8 [--rate-hz 1000]

1. Latency: the main window on the simulated devices in real time (1 kHz, the dynamic
   filter live) runs the dynamic law; a 10 ms probe timer in the GUI thread records how
   late each of its ticks comes. Target: p99 < 30 ms. The same again in instant mode,
   where the worker computes flat out and competes for the interpreter.
2. Redraw: the stream plots hold a 60 s window of every channel at 1 kHz (60 000 points
   per curve); each frame appends 1/30 s of new samples, copies the buffer out and
   renders the widget (grab). Target: >= 30 frames per second offscreen.
3. With --modules N instead: the window opens an N-module session folder (simulated,
   --rate-hz, the seed's law) and calibrates it, its filters in spawned processes, while
   the probe runs; then shows a row per module. Target: p99 < 50 ms. (The window runs one
   triad live; N modules live are not wired to it, docs/multi_module.md section 4.)
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
import numpy as np  # noqa: E402
from PySide6.QtCore import QElapsedTimer, QEventLoop, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

PROBE_MS = 10


class LatencyProbe:
    """A 10 ms timer in the GUI thread that records how late each tick comes (ms)."""

    def __init__(self):
        self.lateness: list[float] = []
        self.clock = QElapsedTimer()
        self._timer = QTimer()
        self._timer.setTimerType(Qt.PreciseTimer)  # a coarse timer's own slack (5 %) is not the event loop's fault
        self._timer.setInterval(PROBE_MS)
        self._timer.timeout.connect(self._tick)
        self._last = 0

    def start(self) -> None:
        self.clock.start()
        self._timer.start()

    def stop(self) -> np.ndarray:
        self._timer.stop()
        return np.array(self.lateness, float)

    def _tick(self) -> None:
        now = self.clock.elapsed()
        self.lateness.append(max(0, now - self._last - PROBE_MS))
        self._last = now


def latency_during_run(instant: bool, oscillation_s: float) -> np.ndarray:
    from triadcal.app.gui.app import build_main_window
    from triadcal.estimator.runfile import LevelCheck
    from triadcal.estimator.trajectory import HarmonicLaw

    window = build_main_window("sim", instant=instant, wizard=False,
                               recording_root=Path(tempfile.mkdtemp(prefix="triadcal-bench-")))
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    if not c.connect_devices():
        raise SystemExit("could not open the simulated devices")
    c.settings.level_check = LevelCheck(30.0, 0.5)
    c.settings.dynamic_law = HarmonicLaw(oscillation_s=oscillation_s)
    probe = LatencyProbe()
    loop = QEventLoop()
    c.job_finished.connect(lambda name, ok, message: loop.quit())
    window.tabs.setCurrentWidget(window.estimate_plots if instant else window.traces)
    probe.start()
    if not c.run_procedures(("dynamic",)):
        raise SystemExit("the run did not start")
    loop.exec()
    lateness = probe.stop()
    ok = "dynamic" in c.session.results
    window.close()
    if not ok:
        raise SystemExit("the run failed: see the log")
    return lateness


def latency_during_session(modules: int, rate_hz: float) -> tuple[np.ndarray, float]:
    """Probe lateness while the window calibrates a session folder of `modules` modules, and
    the wall time from the open to the results."""
    from triadcal.app.gui.app import build_main_window
    from triadcal.estimator.multi.simulate import evenly, write_simulated_session
    from triadcal.estimator.simulate import preset, with_overrides

    base = with_overrides(preset("table4-exp1", np.random.default_rng(0)), sample_rate_hz=rate_hz)
    folder = Path(tempfile.mkdtemp(prefix="triadcal-bench-session-"))
    write_simulated_session(folder, base, evenly(base, modules), np.random.default_rng(1), "benchmark")
    window = build_main_window("sim", instant=True, wizard=False, recording_root=folder / "recordings")
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    probe = LatencyProbe()
    loop = QEventLoop()
    c.job_finished.connect(lambda name, ok, message: loop.quit())
    probe.start()
    if not c.open_file(folder):
        raise SystemExit("the session did not open")
    loop.exec()
    wall_s = probe.clock.elapsed() / 1e3
    lateness = probe.stop()
    ok = c.session.modules is not None and len(c.session.modules.serials) == modules
    window.close()
    if not ok:
        raise SystemExit("the session was not calibrated: see the log")
    return lateness, wall_s


def redraw_rate(frames: int, rate_hz: float = 1000.0, window_s: float = 60.0) -> float:
    from triadcal.app.gui.plots import TracePlots
    from triadcal.app.session.live_buffer import LiveBuffer

    plots = TracePlots(window_s)
    plots.resize(1200, 800)
    plots.show()
    buffer = LiveBuffer(int(window_s * rate_hz))
    rng = np.random.default_rng(0)

    def block(t0, n):
        t = t0 + np.arange(n) / rate_hz
        angles = np.column_stack([2 * np.pi * np.sin(2 * np.pi * t / 30), np.pi / 2 * np.sin(2 * np.pi * t / 12)])
        outputs = 1500 + 174 * np.column_stack([np.cos(angles[:, 0]), np.sin(angles[:, 1]), np.sin(angles[:, 0])])
        return t, angles, outputs + rng.normal(0, 2.6, outputs.shape)

    n = int(window_s * rate_hz)
    buffer.append(*block(0.0, n))
    per_frame = int(rate_hz / 30)
    t_next = window_s
    start = time.perf_counter()
    for _ in range(frames):
        buffer.append(*block(t_next, per_frame))
        t_next += per_frame / rate_hz
        plots.show_samples(buffer.snapshot())
        plots.grab()  # a real render (a repaint() of a widget offscreen may paint nothing)
    elapsed = time.perf_counter() - start
    points = len(buffer.snapshot())
    plots.close()
    print(f"redraw: {len(plots.curves)} curves of {points} points each, {frames} frames in {elapsed:.2f} s")
    return frames / elapsed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--oscillation-s", type=float, default=30.0, help="regime II length of the live run")
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--modules", type=int, help="measure a session of this many modules instead")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="the session's sample rate (with --modules)")
    args = parser.parse_args()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    if args.modules:
        late, wall_s = latency_during_session(args.modules, args.rate_hz)
        print(f"event-loop lateness while a {args.modules}-module session at {args.rate_hz:g} Hz is calibrated "
              f"({wall_s:.1f} s): {len(late)} probe ticks, median {np.median(late):.1f} ms, "
              f"p99 {np.percentile(late, 99):.1f} ms, max {late.max():.0f} ms (target p99 < 50 ms)")
        return 0
    fps = redraw_rate(args.frames)
    print(f"redraw rate: {fps:.1f} frames/s (target >= 30)")
    for instant in (False, True):
        late = latency_during_run(instant, args.oscillation_s)
        mode = "instant (worker flat out)" if instant else "real time, 1 kHz"
        print(f"event-loop lateness, {mode}: {len(late)} probe ticks, median {np.median(late):.1f} ms, "
              f"p99 {np.percentile(late, 99):.1f} ms, max {late.max():.0f} ms (target p99 < 30 ms in real time)")
    del app
    return 0


if __name__ == "__main__":
    sys.exit(main())
