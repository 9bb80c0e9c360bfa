"""The device panel: plugin choice per device kind, its settings as a typed form, status (with
why the last connect failed, in red, until one succeeds), live readouts."""
from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)

from triadcal.app.session.profile import DeviceChoice, Profile
from triadcal.plugins.registry import DEVICE_KINDS, DeviceRegistry

from .settings_form import SettingsForm

FAILURE_STYLE = "color: #c0392b;"


class DevicePanel(QWidget):
    connect_requested = Signal()
    disconnect_requested = Signal()

    def __init__(self, registry: DeviceRegistry, profile: Profile, parent=None):
        super().__init__(parent)
        self.registry = registry
        self.profile = profile
        self.combos: dict[str, QComboBox] = {}
        self._settings: dict[str, dict] = {kind: dict(profile.devices[kind].settings) for kind in DEVICE_KINDS}
        form = QFormLayout()
        for kind in DEVICE_KINDS:
            combo = QComboBox()
            combo.addItems(registry.names(kind))
            combo.setCurrentText(profile.devices[kind].device)
            combo.currentTextChanged.connect(lambda _text, k=kind: self._show_settings(k))
            form.addRow(kind, combo)
            self.combos[kind] = combo
        self.kind_shown = QComboBox()
        self.kind_shown.addItems(DEVICE_KINDS)
        self.kind_shown.currentTextChanged.connect(self._show_settings)
        self.settings = SettingsForm()
        self.settings.edited.connect(self._on_setting_edited)
        self.settings.refused.connect(lambda _name, reason: self.status.setText(f"{self.kind_shown.currentText()} "
                                                                                f"{reason}"))
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(self.settings)
        self.connect_button = QPushButton("Connect")
        self.connect_button.clicked.connect(self.connect_requested)
        self.disconnect_button = QPushButton("Disconnect")
        self.disconnect_button.clicked.connect(self.disconnect_requested)
        self.status = QLabel("not connected")
        self.status.setWordWrap(True)
        self.failure = QLabel("")
        self.failure.setWordWrap(True)
        self.failure.setStyleSheet(FAILURE_STYLE)
        self.failure.setTextInteractionFlags(Qt.TextSelectableByMouse)  # to copy into a search or a report
        self.failure.hide()
        self.readouts = {name: QLabel("-") for name in ("lambda1", "lambda2", "wx", "wy", "wz")}
        grid = QGridLayout()
        for row, (name, label) in enumerate(self.readouts.items()):
            grid.addWidget(QLabel(name), row, 0)
            label.setMinimumWidth(110)
            grid.addWidget(label, row, 1)
        devices = QGroupBox("Devices")
        devices.setLayout(form)
        settings_box = QGroupBox("Connection settings")
        settings_layout = QVBoxLayout(settings_box)
        settings_layout.addWidget(self.kind_shown)
        settings_layout.addWidget(scroll)
        buttons = QHBoxLayout()
        buttons.addWidget(self.connect_button)
        buttons.addWidget(self.disconnect_button)
        readout_box = QGroupBox("Live readouts")
        readout_box.setLayout(grid)
        layout = QVBoxLayout(self)
        layout.addWidget(devices)
        layout.addWidget(settings_box, 1)
        layout.addLayout(buttons)
        layout.addWidget(self.status)
        layout.addWidget(self.failure)
        layout.addWidget(readout_box)
        self._show_settings("stand")
        self.set_connected(False)

    def choices(self) -> dict[str, DeviceChoice]:
        out = {}
        for kind, combo in self.combos.items():
            defaults = self.registry.get(kind, combo.currentText()).settings
            settings = {k: v for k, v in self._settings[kind].items() if k in defaults}
            out[kind] = DeviceChoice(combo.currentText(), settings)
        return out

    def show_choices(self, choices: dict[str, DeviceChoice]) -> None:
        """Show what was actually connected (the virtual lab connects devices of its own)."""
        for kind, choice in choices.items():
            if kind in self.combos:
                self.combos[kind].blockSignals(True)
                self.combos[kind].setCurrentText(choice.device)
                self.combos[kind].blockSignals(False)
                self._settings[kind] = dict(choice.settings)
        self._show_settings(self.kind_shown.currentText())

    def _show_settings(self, kind: str) -> None:
        if kind not in self.combos:
            return
        self.kind_shown.setCurrentText(kind)
        schema = self.registry.get(kind, self.combos[kind].currentText()).schema
        self.settings.show_schema(schema, self._settings[kind])

    def _on_setting_edited(self, key: str, value) -> None:
        kind = self.kind_shown.currentText()
        self._settings[kind][key] = value
        title = self.registry.get(kind, self.combos[kind].currentText()).schema[key].title()
        self.status.setText(f"{kind} setting: {title} = {'not set' if value is None else repr(value)}")

    def show_connect_failure(self, reason: str) -> None:
        """Why the connect failed, under the status, until a connect succeeds."""
        self.failure.setText(f"connect failed: {reason}")
        self.failure.show()

    def set_connected(self, connected: bool, text: str | None = None) -> None:
        if connected:
            self.failure.clear()
            self.failure.hide()
        self.connect_button.setEnabled(not connected)
        self.disconnect_button.setEnabled(connected)
        for combo in self.combos.values():
            combo.setEnabled(not connected)
        self.settings.setEnabled(not connected)
        if text is not None:
            self.status.setText(text)

    def show_readout(self, angles_deg, outputs_mV) -> None:
        for name, value in zip(("lambda1", "lambda2"), angles_deg):
            self.readouts[name].setText(f"{value:9.3f} deg")
        for name, value in zip(("wx", "wy", "wz"), outputs_mV):
            self.readouts[name].setText(f"{value:9.2f} mV")
