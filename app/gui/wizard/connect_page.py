"""Step 2: connect the devices and check both streams: alive, sample rate, noise at rest."""
from __future__ import annotations

from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton

from .common import StepPage

CHECK_SECONDS = 2.0


class ConnectPage(StepPage):
    def __init__(self, controller, device_choices):
        super().__init__(controller, "2. Connect and check", (
            "Choose the devices in the Devices panel (the simulated ones by default), press Connect, "
            f"then Check streams: the app records {CHECK_SECONDS:g} s with the stand at rest and checks that both "
            "streams are alive, the sample rate and the noise level."))
        self._choices = device_choices
        self.connect_button = QPushButton("Connect")
        self.connect_button.clicked.connect(self._connect)
        self.check_button = QPushButton("Check streams")
        self.check_button.clicked.connect(self._check)
        self.report = QLabel("")
        self.report.setWordWrap(True)
        buttons = QHBoxLayout()
        buttons.addWidget(self.connect_button)
        buttons.addWidget(self.check_button)
        buttons.addStretch(1)
        layout = self.body()
        layout.addLayout(buttons)
        layout.addWidget(self.report)
        layout.addStretch(1)
        layout.addWidget(self.check)
        controller.connected_changed.connect(self._on_connected)
        self._on_connected(controller.devices is not None)

    def _on_connected(self, connected: bool) -> None:
        self.check_button.setEnabled(connected)
        self.set_check("connected: now check the streams" if connected else "not connected", None)

    def _connect(self) -> None:
        self.controller.connect_devices(self._choices())

    def _check(self) -> None:
        self.run_job("stream check", "check_streams", (CHECK_SECONDS, self.controller.settings.K_nominal), self._show,
                     streams=True)

    def _show(self, result) -> None:
        self.controller.stream_check = result
        rate = self.controller.devices.sample_rate_hz
        noise = ", ".join(f"{n:.1f}" for n in result.noise_mg)
        self.report.setText(
            f"accelerometer stream: {result.output_samples} samples, {result.output_rate_hz:.1f} Hz "
            f"(module says {rate:g} Hz)\nangle stream: {result.angle_samples} readings, "
            f"{result.angle_rate_hz:.1f} Hz\nnoise at rest (x, y, z): {noise} mg per sample; lost samples: "
            f"{result.lost}{_timing_text(result)}")
        problems = result.problems(rate)
        self.set_check("streams OK" if not problems else "; ".join(problems), not problems)

    def is_done(self) -> bool:
        devices, result = self.controller.devices, self.controller.stream_check
        return devices is not None and result is not None and not result.problems(devices.sample_rate_hz)


def _timing_text(result) -> str:
    """The streams' clocks against the host's and their latency spread, where measured."""
    parts = [f"{name} {timing.rate_error_ppm:+.0f} ppm, latency spread {timing.latency_spread_ms:.1f} ms"
             for name, timing in (("accelerometer", result.output_timing), ("stand", result.angle_timing))
             if timing is not None]
    return "\nagainst the host's clock: " + "; ".join(parts) if parts else ""
