"""The driver on scripted bytes (loop://) and on its emulator over the kit's InstantLink:
counts as the simulator's truth has them, gaps counted, a corrupt line ending the stream."""
import numpy as np
import pytest
import serial

from triadcal.estimator.simulate import preset, with_overrides
from triadcal.plugins.api import DeviceTimeout, ManualClock, ProtocolError
from triadcal.plugins.emulation.rig import EmulatedRig
from triadcal.plugins.testing import InstantLink, collect
from triadcal.plugins.wire import DeviceTimeSync
from triadcal_example import protocol as p
from triadcal_example.driver import LineModule
from triadcal_example.emulator import LineModuleEmulator


def scripted(data: bytes):
    """An open_port that hands the driver a loop:// port already holding `data`, as if sent by a module."""
    port = serial.serial_for_url("loop://", timeout=0.02)
    port.write(data)
    return lambda url, baudrate, device: port


def drain(module, samples):
    """(t, counts, lost) of the first `samples` samples; the driver's reads wait for them themselves."""
    return collect(module.read_outputs, lambda t, w: len(t) >= samples, poll_s=0.0)


def test_scripted_lines_become_samples_with_gaps_counted_and_a_corrupt_line_ends_the_stream():
    lines = [p.encode_sample(k, 0.01 * k, (10 * k, -k, 7)) for k in (0, 1, 3, 4)]
    module = LineModule("loop://", time_sync=DeviceTimeSync(ManualClock(100.0)),
                        open_port=scripted(p.encode_info(100.0, "SCRIPT") + p.encode_ok("START") + b"".join(lines)
                                           + b"5,50000,1,2\n"))
    module.open()
    assert (module.info.model, module.sample_rate_hz, module.unit) == ("SCRIPT", 100.0, "counts")
    module.start()
    t, counts, lost = drain(module, 4)
    np.testing.assert_allclose(t, 100.0 + 0.01 * np.array([0, 1, 3, 4]))  # the module's clock on the host's base
    np.testing.assert_array_equal(counts, [[0, 0, 7], [10, -1, 7], [30, -3, 7], [40, -4, 7]])
    assert lost == 1
    with pytest.raises(ProtocolError, match=r"example-lines: sample line '5,50000,1,2' has 4 fields"):
        module.read_outputs()


def test_a_module_that_never_answers_times_out_at_open():
    module = LineModule("loop://", timeout_s=0.1, open_port=scripted(b""))
    with pytest.raises(DeviceTimeout, match="example-lines INFO: no reply within 0.1 s"):
        module.open()


def test_outputs_at_rest_are_the_simulators_in_counts_of_the_lsb():
    clock = ManualClock()
    config = with_overrides(preset("table4-exp1", np.random.default_rng(0)), noise_mg=0.0, sample_rate_hz=200.0)
    rig = EmulatedRig(config, np.random.default_rng(0), clock=clock)
    link = InstantLink(clock)
    emulator = LineModuleEmulator(rig, link, lsb_uV=50.0)
    link.serve(emulator)
    module = LineModule(link.url, open_port=link.open_port, time_sync=DeviceTimeSync(clock))
    module.open()
    module.start()
    t, counts, lost = drain(module, 50)
    module.close()
    assert lost == 0 and emulator.commands == ["INFO", "START", "STOP"]
    np.testing.assert_allclose(counts * 50e-3, rig.virtual.outputs(t), atol=25e-3)  # within half an LSB, in mV
    assert counts[0, 0] * 50e-3 > 1600  # the x axis points up at rest: W0 + K
