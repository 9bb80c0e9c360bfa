"""A stream board's optional fields on real bytes (issues 26, 27): `temp` and `gx, gy, gz` in its
layout reach the driver's blocks as temp_C and gyro_dps (deg/s, through gyro_scale_dps) against
the emulated rig's temperature and the platter's true rate; a layout without them gives neither."""
import dataclasses

import numpy as np
import pytest

from triadcal.estimator.gyro.simulate import true_rate_dps
from triadcal.estimator.simulate import with_overrides
from triadcal.plugins.emulation.rig import EmulatorHost
from triadcal.plugins.testing.harness import collect

from . import test_module_stream as stream_tests

IMU_CSV = {**stream_tests.CSV, "fields": "t,wx,wy,wz,temp,gx,gy,gz"}
# the gyro in int16 counts of 0.01 deg/s: the law's rates (up to 75 deg/s) fit
IMU_FRAMES = {**stream_tests.CSV, "format": "binary", "fields": "t,wx,wy,wz,temp,gx,gy,gz",
              "frame": "<dffffhhh", "sync": "AA 55", "checksum": "crc16-ccitt", "gyro_scale_dps": 0.01}


def _blocks(board, samples: int = 400):
    """The module's non-empty blocks while the platter runs its law from its first turn."""
    config = board.rig.config
    with EmulatorHost(board.rig, [board.emulator]):
        module = board.module
        module.open()
        blocks = []
        try:
            # from a moment ahead: a board streams unasked, and a law started at `now` would rewrite
            # the stand's motion under samples already sent
            start_s = board.rig.clock.now() + 0.5
            board.rig.stand.run_trajectory(start_s, dataclasses.replace(config.trajectory, still_s=0.0))
            module.start()
            collect(lambda: blocks.append(module.read_outputs()) or blocks[-1], lambda t, w: len(t) >= samples,
                    10.0, 0.01)
        finally:
            module.close()
    return [b for b in blocks if len(b.t_s)]


@pytest.mark.parametrize("settings,gyro_tolerance", [(IMU_CSV, 1e-9), (IMU_FRAMES, 0.005 + 1e-9)],
                         ids=["csv", "binary"])
def test_a_boards_temperature_and_gyro_reach_its_blocks(rig_config, tcp_link, settings, gyro_tolerance):
    config = with_overrides(rig_config(), warming_C_per_h=3600.0)  # 1 deg C a second
    board = stream_tests.Board(config, tcp_link, settings)
    blocks = _blocks(board)
    assert blocks and all(b.temp_C is not None and b.gyro_dps is not None for b in blocks)
    t_device = np.concatenate([b.t_device_s for b in blocks])
    t_rig = t_device + board.emulator.power_on_s  # the board's time is since its power-on
    gyro = np.vstack([b.gyro_dps for b in blocks])
    truth = true_rate_dps(board.rig.virtual.config, t_rig, None)
    assert np.abs(truth).max() > 1.0  # the platter turns
    assert gyro == pytest.approx(truth, abs=gyro_tolerance)
    temp = np.concatenate([b.temp_C for b in blocks])
    assert temp == pytest.approx(config.true_temperature_C(t_rig), abs=1 / 32 + 0.05)  # the sensor's quantum, noise


def test_a_layout_without_them_gives_blocks_without_them(rig_config, tcp_link):
    board = stream_tests.Board(with_overrides(rig_config(), warming_C_per_h=3600.0), tcp_link, stream_tests.CSV)
    blocks = _blocks(board, samples=50)
    assert blocks and all(b.temp_C is None and b.gyro_dps is None and b.outputs.shape[1] == 3 for b in blocks)
