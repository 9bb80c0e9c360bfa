"""The emulator on one end of a socat pty pair, the driver on the other: two serial ports
wired together, as with a null-modem cable in a lab."""
import shutil
import subprocess

import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.stand_serial.driver import SerialStand


@pytest.fixture
def socat_pair(tmp_path, wait_until):
    if shutil.which("socat") is None:
        pytest.skip("socat is not installed")
    a, b = tmp_path / "ttyEmulator", tmp_path / "ttyHost"
    process = subprocess.Popen(["socat", f"pty,raw,echo=0,link={a}", f"pty,raw,echo=0,link={b}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_until(lambda: a.exists() and b.exists(), what="socat's pty pair")
        yield str(a), str(b)
    finally:
        process.terminate()
        process.wait(timeout=5)


def test_the_driver_talks_to_the_emulator_through_a_socat_pair(socat_pair, rig_config, collect):
    emulator_end, host_end = socat_pair
    with serve(["stand-serial"], rig_config(), np.random.default_rng(0), link="serial",
               serial_ports=[(emulator_end, host_end)], clock=SimClock(20.0)) as served:
        assert served.addresses["stand-serial"] == host_end
        stand = SerialStand(host_end, timeout_s=1.0)
        stand.open()
        try:
            assert stand.info.model == "EMU-2AX"
            stand.move_to(10 * DEG, 20 * DEG)
            collect(stand.read_angles, lambda t, a: len(a) and np.allclose(a[-1], (10 * DEG, 20 * DEG), atol=1e-8))
        finally:
            stand.close()
