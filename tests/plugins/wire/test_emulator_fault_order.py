"""A stand emulator behind a slow link keeps a fault behind the readings taken before it, as a
UART or a CAN bus would: a driver ends the stream at the fault, so a fault that overtook
them would lose readings the stand had taken. Polled by hand on the rig's time: exact."""
import can
import numpy as np

from triadcal.plugins.emulation.rig import EmulatedRig
from triadcal.plugins.emulation.timing import LinkTiming
from triadcal.plugins.stand_can import protocol as can_protocol
from triadcal.plugins.stand_can.emulator import StandCanEmulator
from triadcal.plugins.stand_serial import protocol as serial_protocol
from triadcal.plugins.stand_serial.emulator import StandSerialEmulator

SLOW = LinkTiming(latency_ms=50.0, jitter_ms=0.0, clock_error_ppm=0.0)
RATE_HZ = 100
FAULT_AT_S = 1.0
FAULT_SAMPLE = 100  # the sample taken at FAULT_AT_S


class MemoryLink:
    """The emulator's end of a serial link, in memory: what the host sends, what it receives."""

    connected, session = True, 1

    def __init__(self):
        self.to_emulator, self.to_host = b"", b""

    def read(self) -> bytes:
        data, self.to_emulator = self.to_emulator, b""
        return data

    def write(self, data: bytes) -> None:
        self.to_host += data


def run_to_a_fault(emulator, inject) -> None:
    """Streams for FAULT_AT_S, injects the fault at a poll that finds a backlog of readings
    still in flight, then polls until the link has delivered everything."""
    for now in (0.0, 0.5):
        emulator.poll(now)
    inject()
    for now in (FAULT_AT_S, 2.0):
        emulator.poll(now)


def test_serial_stand_sends_the_fault_after_the_readings_before_it(rig_config):
    link = MemoryLink()
    emulator = StandSerialEmulator(EmulatedRig(rig_config(), np.random.default_rng(0)), link, timing=SLOW)
    link.to_emulator = serial_protocol.encode_command("STREAM", float(RATE_HZ))
    run_to_a_fault(emulator, lambda: emulator.inject_fault("F02"))
    messages = [serial_protocol.parse_stand_line(line) for line in link.to_host.split(b"\n") if line]
    at = next(i for i, m in enumerate(messages) if isinstance(m, serial_protocol.FaultReport))
    before = [m.t_s for m in messages[:at] if isinstance(m, serial_protocol.Telemetry)]
    after = [m.t_s for m in messages[at:] if isinstance(m, serial_protocol.Telemetry)]
    assert before[-1] == FAULT_AT_S and len(before) == FAULT_SAMPLE + 1  # 0, 0.01, .. 1.0: none missing
    assert min(after, default=np.inf) > FAULT_AT_S


def test_can_stand_sends_the_emergency_after_the_readings_before_it(rig_config):
    with can.Bus(interface="virtual", channel="fault-order") as host, \
            can.Bus(interface="virtual", channel="fault-order") as bus:
        node = 0x10
        emulator = StandCanEmulator(EmulatedRig(rig_config(), np.random.default_rng(0)), bus, node=node, timing=SLOW)
        stream = can_protocol.encode_command(node, can_protocol.OP_STREAM, RATE_HZ)
        host.send(can.Message(arbitration_id=stream.arbitration_id, data=stream.data, is_extended_id=False))
        run_to_a_fault(emulator, lambda: emulator.inject_fault(0x02))
        frames = []
        while (message := host.recv(timeout=0)) is not None:
            frames.append(can_protocol.decode(node, can_protocol.CanFrame(message.arbitration_id, bytes(message.data))))
    at = next(i for i, m in enumerate(frames) if isinstance(m, can_protocol.Emergency))
    before = [m.seq for m in frames[:at] if isinstance(m, can_protocol.AngleHalf) and m.axis == 0]
    after = [m.seq for m in frames[at:] if isinstance(m, can_protocol.AngleHalf) and m.axis == 0]
    assert before == list(range(FAULT_SAMPLE + 1))
    assert min(after, default=np.inf) > FAULT_SAMPLE
