"""Wall time of simulated runs through the procedure runner in instant mode, with and
without the recorder: how fast tests and demos go. Run by hand:

    .venv/bin/python benchmarks/acquisition_instant_run.py
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.api import DeviceContext, ManualClock
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.sim import plugin as sim_plugin


def one_run(registry, preset, trajectory, chunk_s, directory: Path | None):
    context = DeviceContext(clock=ManualClock(), instant=True)
    stand = registry.get("stand", "sim").create(context, preset=preset, chunk_s=chunk_s)
    module = registry.get("module", "sim").create(context, preset=preset, chunk_s=chunk_s)
    stand.open(), module.open()
    recorder = Recorder(directory) if directory else None
    start = time.perf_counter()
    outcome = ProcedureRunner(stand, module, trajectory, clock=context.clock, recorder=recorder).run()
    elapsed = time.perf_counter() - start
    assert outcome.complete, outcome.message
    export = None
    if directory:
        start = time.perf_counter()
        recording_to_run(read_recording(directory))
        export = time.perf_counter() - start
    return outcome, elapsed, export


def main() -> None:
    registry = load_plugins(discover=False, extra={"sim": sim_plugin}).registry
    cases = [("dynamic law, 1 kHz", "table4-exp1", HarmonicLaw()),
             ("12-position static, 100 Hz, 60 s dwells", "static-12", StaticPlan.standard(12))]
    print(f"{'run':42s} {'chunk':>6s} {'recorder':>8s} {'samples':>8s} {'run s':>7s} {'wall s':>7s} "
          f"{'x real':>7s} {'read back s':>11s}")
    with tempfile.TemporaryDirectory() as tmp:
        for label, preset, trajectory in cases:
            for chunk_s in (0.1, 0.25, 0.5):
                for record in (False, True):
                    directory = Path(tmp) / f"{preset}-{chunk_s}-{record}" if record else None
                    outcome, elapsed, export = one_run(registry, preset, trajectory, chunk_s, directory)
                    print(f"{label:42s} {chunk_s:6.2f} {str(record):>8s} {outcome.samples:8d} "
                          f"{outcome.duration_s:7.1f} {elapsed:7.2f} {outcome.duration_s / elapsed:7.0f} "
                          f"{'' if export is None else f'{export:.2f}':>11s}")


if __name__ == "__main__":
    main()
