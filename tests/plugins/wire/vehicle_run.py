"""An emulated MAVLink vehicle recorded through the module, the recorder and the export: what the
data-path tests of its optional fields (temperature, gyro) share."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from triadcal.app.recording.reader import export_run
from triadcal.app.recording.recorder import Recorder
from triadcal.estimator.runfile import RunMeta
from triadcal.plugins.api import AngleBlock, DeviceContext, OutputBlock
from triadcal.plugins.emulation.links import UdpLink
from triadcal.plugins.emulation.rig import EmulatedRig, EmulatorHost, SimClock
from triadcal.plugins.module_mavlink import plugin
from triadcal.plugins.module_mavlink.emulator import ModuleMavlinkEmulator
from triadcal.plugins.testing import collect


def vehicle_blocks(rig: EmulatedRig, clock: SimClock, samples: int = 200,
                   on_start: Callable[[], None] = lambda: None) -> list[OutputBlock]:
    """The module's blocks of HIGHRES_IMU at 100 Hz from the rig's vehicle, until `samples` arrived;
    on_start runs just before the stream starts."""
    emulator = ModuleMavlinkEmulator(rig, UdpLink(), messages=("HIGHRES_IMU",))
    host = EmulatorHost(rig, [emulator]).start()
    try:
        module = plugin.create(plugin.SETTINGS.resolve({"url": emulator.link.url, "timeout_s": 1.0,
                                                        "rate_hz": 100.0}), DeviceContext(clock=clock))
        module.open()
        try:
            on_start()
            module.start()
            blocks: list[OutputBlock] = []
            collect(lambda: blocks.append(module.read_outputs()) or blocks[-1], lambda t, w: len(t) >= samples,
                    10.0, 0.01)
        finally:
            module.close()
    finally:
        host.close()
    return [b for b in blocks if len(b.t_s)]


def recorded_and_exported(blocks: list[OutputBlock], folder: Path) -> Path:
    """The blocks recorded in folder/rec (angle readings at rest around them) and exported to folder/run.csv."""
    recorder = Recorder(folder / "rec", meta=RunMeta())
    recorder.start()
    for block in blocks:
        recorder.write_outputs(block)
    t_host = np.concatenate([b.t_s for b in blocks])
    recorder.write_angles(AngleBlock(np.linspace(t_host[0] - 1.0, t_host[-1] + 1.0, 50), np.zeros((50, 2))))
    recorder.finish(status="complete", message="done")
    export_run(folder / "rec", folder / "run.csv")
    return folder / "run.csv"
