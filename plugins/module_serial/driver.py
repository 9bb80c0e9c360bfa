"""The serial accelerometer-module driver: the AccelerometerModule API over binary frames."""
from __future__ import annotations

from triadcal.plugins.api import (
    AccelerometerModule,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    MonotonicClock,
    OutputBlock,
    ProtocolError,
)
from triadcal.plugins.wire import DeviceTimeSync, SequenceCounter, SerialLink, StreamBuffer, open_serial_url

from . import protocol as p

PLUGIN = "module_serial"  # the entry-point name, as DeviceInfo.plugin


class SerialModule(AccelerometerModule):
    """Reads the module's rate and LSB at open; start() starts the sample stream.

    Outputs are converted from counts to mV with the module's LSB. A frame with a bad
    CRC is skipped (the decoder resynchronises); more than max_corrupt_frames of them
    end the stream with a ProtocolError.
    """

    unit = "mV"

    def __init__(self, url: str, *, baudrate: int = 921600, sample_rate_hz: float | None = None,
                 timeout_s: float = 1.0, max_corrupt_frames: int = 0, time_sync: DeviceTimeSync | None = None,
                 open_port=open_serial_url, name: str = "module-serial"):
        self.url, self.baudrate, self.timeout_s = url, baudrate, timeout_s
        self.requested_rate_hz = sample_rate_hz
        self.max_corrupt_frames = max_corrupt_frames
        self.name = name
        self.info = DeviceInfo("module", PLUGIN)
        self.sample_rate_hz = float("nan")  # read from the module by open()
        self._mV_per_count = float("nan")
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._decoder = p.FrameDecoder()
        self._seq = SequenceCounter(2**32)
        self._samples = StreamBuffer(3, name)
        self._link = SerialLink(url, baudrate, name, self._on_bytes, self._samples, open_port)

    @property
    def corrupt_frames(self) -> int:
        return self._decoder.corrupt

    def open(self) -> None:
        self._link.open()
        try:
            if self.requested_rate_hz is not None:
                self._command(p.encode_set_rate(self.requested_rate_hz), p.SET_RATE)
            frame = self._send(p.encode_frame(p.INFO_REQUEST), lambda f: f.type == p.INFO, "INFO")
            try:
                info = p.parse_info(frame.payload)
            except ProtocolError as exc:
                raise ProtocolError(f"{self.name}: {exc}") from None
        except DeviceError:
            self.close()
            raise
        self.info = DeviceInfo("module", PLUGIN, info.model)
        self.sample_rate_hz = info.rate_hz
        self._mV_per_count = info.lsb_nV * 1e-6

    def close(self) -> None:
        if not self._link.is_open:
            return
        self._samples.end_before_close(self.stop, "the stream")
        self._link.close()

    def start(self) -> None:
        self._seq.reset()
        self._command(p.encode_frame(p.START), p.START)
        self._samples.expect(True)

    def stop(self) -> None:
        """Stops the stream, also after a fault; raises the DeviceError that kept the STOP
        from being confirmed."""
        self._samples.expect(False)
        self._command(p.encode_frame(p.STOP), p.STOP)

    def read_outputs(self) -> OutputBlock:
        taken = self._samples.take(self.timeout_s)
        return OutputBlock(taken.t, taken.rows * self._mV_per_count, self.unit, taken.lost, taken.t_device,
                           taken.t_received)

    # --- the link ---

    def _command(self, frame: bytes, command: int) -> None:
        reply = self._send(frame, lambda f: f.type == p.ACK and f.payload[:1] == bytes((command,)),
                           p.COMMANDS[command])
        _, status = p.parse_ack(reply.payload)
        if status != p.ACK_OK:
            raise DeviceError(f"{self.name}: {p.COMMANDS[command]} refused: "
                              f"{p.ACK_STATUS.get(status, f'status {status}')}")

    def _send(self, frame: bytes, matches, what: str) -> p.Frame:
        error = self._samples.error
        refuse = error if isinstance(error, DeviceDisconnected) else None  # a fault still lets STOP through
        return self._link.exchange(frame, matches, what, self.timeout_s, refuse)

    def _on_bytes(self, data: bytes) -> None:
        self._samples.touch()
        corrupt_before = self._decoder.corrupt
        for frame in self._decoder.feed(data):
            if frame.type == p.SAMPLE:
                self._on_sample(frame)
            else:
                self._link.replies.put(frame)
        if self._decoder.corrupt > corrupt_before and self._decoder.corrupt > self.max_corrupt_frames:
            self._samples.fail(ProtocolError(
                f"{self.name}: frame with a bad CRC from the module ({self._decoder.corrupt} so far, "
                f"{self.max_corrupt_frames} tolerated)"))

    def _on_sample(self, frame: p.Frame) -> None:
        try:
            sample = p.parse_sample(frame.payload)
        except ProtocolError as exc:
            self._samples.fail(ProtocolError(f"{self.name}: {exc}"))
            return
        lost = self._seq.feed(sample.seq)
        if lost is not None:
            self._samples.append_stamped(self._time, sample.t_s, sample.counts, lost)
