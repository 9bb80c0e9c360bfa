"""GUI responsiveness: event-loop latency during a live 1 kHz run, and the live plots' redraw rate.

    .venv/bin/python benchmarks/gui_responsiveness.py [--oscillation-s 30] [--frames 150]
    .venv/bin/python benchmarks/gui_responsiveness.py --modules 8 [--rate-hz 1000] [--live]

1. Latency: the main window on the simulated devices in real time (1 kHz, the dynamic
   filter live) runs the dynamic law; a 10 ms probe timer in the GUI thread records how
   late each of its ticks comes. Target: p99 < 30 ms. The same again in instant mode,
   where the worker computes flat out and competes for the interpreter.
2. Redraw: the stream plots hold a 60 s window of every channel at 1 kHz (60 000 points
   per curve); each frame appends 1/30 s of new samples, copies the buffer out and
   renders the widget (grab). Target: >= 30 frames per second offscreen.
   --against COMMIT runs the same on that commit's code too, twice each, alternating; --hogs N
   with N CPU-bound processes beside it (a lab PC is never idle).
3. With --modules N instead: the window opens an N-module session folder (simulated,
   --rate-hz, the seed's law) and calibrates it, its filters in spawned processes, while
   the probe runs; then shows a row per module. Target: p99 < 50 ms.
   With --live too: the window runs a fixture of N modules (the first N of
   resources/fixtures/example-8.json) on the simulated devices in real time, every module's
   filter live and the "Across modules" tab drawing all of them, then calibrates the
   session; the probe runs throughout. Same target.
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


def probe_job(window, start, what: str) -> tuple[np.ndarray, float]:
    """The probe's lateness from start() (which starts the window's job) until the job ends,
    and the wall time (s)."""
    probe = LatencyProbe()
    loop = QEventLoop()
    window.controller.job_finished.connect(lambda name, ok, message: loop.quit())
    probe.start()
    if not start():
        raise SystemExit(f"{what} did not start")
    loop.exec()
    wall_s = probe.clock.elapsed() / 1e3
    return probe.stop(), wall_s


# --against runs this script on an older commit's code too: where a name moved since, both homes.
def level_check_class():
    try:
        from triadcal.estimator.model import LevelCheck
    except ImportError:  # before the value modules were cut from the file formats
        from triadcal.estimator.runfile import LevelCheck
    return LevelCheck


def fixture_file_functions():
    try:
        from triadcal.estimator.multi.fixture_file import read_fixture, write_fixture
    except ImportError:  # before the fixture's file format had a module of its own
        from triadcal.estimator.multi.fixture import Fixture
        return Fixture.load, lambda path, fixture: fixture.save(path)
    return read_fixture, write_fixture


def connect(window, choices=None) -> None:
    """The devices connected, whether the window opens them at once (older commits) or in the engine's
    process, as a job."""
    c = window.controller
    loop = QEventLoop()
    outcome = []
    c.job_finished.connect(lambda name, ok, message: (outcome.append((ok, message)), loop.quit()))
    started = c.connect_devices(choices)
    if started and c.busy:
        loop.exec()
    if not started or (outcome and not outcome[-1][0]) or c.devices is None:
        raise SystemExit(f"could not open the simulated devices: {outcome}")


def latency_during_run(instant: bool, oscillation_s: float) -> np.ndarray:
    from triadcal.app.gui.app import build_main_window
    LevelCheck = level_check_class()
    from triadcal.estimator.trajectory import HarmonicLaw

    window = build_main_window("sim", instant=instant, wizard=False,
                               recording_root=Path(tempfile.mkdtemp(prefix="triadcal-bench-")))
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    connect(window)
    c.settings.level_check = LevelCheck(30.0, 0.5)
    c.settings.dynamic_law = HarmonicLaw(oscillation_s=oscillation_s)
    window.tabs.setCurrentWidget(window.estimate_plots if instant else window.traces)
    lateness, _ = probe_job(window, lambda: c.run_procedures(("dynamic",)), "the run")
    ok = "dynamic" in c.session.results
    window.close()
    if not ok:
        raise SystemExit("the run failed: see the log")
    return lateness


def latency_during_live_session(modules: int, rate_hz: float, oscillation_s: float,
                                tab: str) -> tuple[np.ndarray, float]:
    """Probe lateness while the window runs a fixture of `modules` modules live in real time and
    then calibrates the session, and the wall time of the whole."""
    from triadcal.app.gui.app import build_main_window
    from triadcal.app.session.profile import DeviceChoice
    LevelCheck = level_check_class()
    from triadcal.estimator.multi.fixture import Fixture
    from triadcal.estimator.trajectory import HarmonicLaw
    from triadcal.resources import resource_dir

    folder = Path(tempfile.mkdtemp(prefix="triadcal-bench-live-session-"))
    read_fixture, write_fixture = fixture_file_functions()
    example = read_fixture(resource_dir() / "fixtures" / "example-8.json")
    write_fixture(folder / "fixture.json", Fixture(example.serials[:modules], example.R_nominal_mm[:modules],
                                                   "benchmark"))
    window = build_main_window("sim", instant=False, wizard=False, recording_root=folder / "recordings")
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    sim = {"preset": "table4-exp1", "seed": 3, "sample_rate_hz": rate_hz}
    connect(window, {kind: DeviceChoice("sim", sim) for kind in ("stand", "module", "level")})
    c.settings.fixture_path = folder / "fixture.json"
    c.settings.level_check = LevelCheck(30.0, 0.5)
    c.settings.dynamic_law = HarmonicLaw(oscillation_s=oscillation_s)
    window.tabs.setCurrentWidget({"estimates": window.estimate_plots, "modules": window.module_plots,
                                  "streams": window.traces}[tab])
    lateness, wall_s = probe_job(window, lambda: c.run_procedures(("dynamic",)), "the session")
    ok = c.session.modules is not None and len(c.session.modules.serials) == modules
    window.close()
    if not ok:
        raise SystemExit("the session failed: see the log")
    return lateness, wall_s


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
    lateness, wall_s = probe_job(window, lambda: c.open_file(folder), "the session's calibration")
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
    parser.add_argument("--live", action="store_true", help="with --modules: run the session live in real time")
    parser.add_argument("--tab", choices=("estimates", "modules", "streams"), default="modules",
                        help="with --modules --live: the tab in front while it runs")
    parser.add_argument("--hogs", type=int, default=0, help="CPU-bound processes running beside it (a busy lab PC)")
    parser.add_argument("--against", metavar="COMMIT",
                        help="run the same measurement on that commit's code too, alternating (benchmarks/against.py)")
    args = parser.parse_args()
    if args.against:
        return run_against(args.against, [a for a in sys.argv[1:] if a not in ("--against", args.against)])
    hogs = start_hogs(args.hogs)
    try:
        return measure(args)
    finally:
        for hog in hogs:
            hog.terminate()


def start_hogs(count: int) -> list:
    import multiprocessing

    hogs = [multiprocessing.get_context("spawn").Process(target=burn, daemon=True) for _ in range(count)]
    for hog in hogs:
        hog.start()
    return hogs


def burn() -> None:
    while True:
        sum(i * i for i in range(10_000))


def run_against(commit: str, args: list[str]) -> int:
    """This measurement on `commit`'s code and on this checkout's, twice each, alternating."""
    import subprocess

    from against import older_code

    with tempfile.TemporaryDirectory() as scratch, older_code(commit, Path(scratch)) as older:
        for round_ in (1, 2):
            for label, env in ((f"commit {commit}", older), ("this checkout", dict(os.environ))):
                print(f"--- {label}, round {round_}", flush=True)
                subprocess.run([sys.executable, __file__, *args], env=env, cwd=scratch, check=True)
    return 0


def measure(args) -> int:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    if args.hogs:
        print(f"with {args.hogs} CPU-bound processes beside it")
    if args.modules:
        if args.live:
            late, wall_s = latency_during_live_session(args.modules, args.rate_hz, args.oscillation_s, args.tab)
        else:
            late, wall_s = latency_during_session(args.modules, args.rate_hz)
        what = f"run live in real time ({args.tab} tab in front), then calibrated" if args.live else "is calibrated"
        print(f"event-loop lateness while a {args.modules}-module session at {args.rate_hz:g} Hz {what} "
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
