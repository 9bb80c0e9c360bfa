"""A device's settings as a form, drawn from its SettingsSchema: each row named by the setting's
title ("Sample rate, Hz"; its key in the tooltip), spin boxes with units, drop-downs for choices,
the serial ports and CAN interfaces this computer has, check boxes, and a line for text; an
optional setting left unset shows what that means ("not set: the preset's"), not a value.
Every edit is checked by the schema's own Setting.check (the same as the command line's);
a value it refuses is marked in red and named below the form, and not taken."""
from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QPalette
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QStackedWidget,
    QVBoxLayout,
    QWidget,
)

from triadcal.app.commands import ports
from triadcal.plugins.api import SettingsError
from triadcal.plugins.settings import Setting, SettingsSchema

INVALID_STYLE = "border: 1px solid #c0392b;"
INT_LIMIT = 2**31 - 1  # what a QSpinBox holds
NO_PORTS = ("No serial ports found (a USB adapter may need its driver). Plug one in and press Refresh, "
            "or type a URL (socket://HOST:PORT).")

Listing = Callable[[], list[tuple[str, str]]]  # what a drop-down offers: (value, what it is)


def serial_ports() -> list[tuple[str, str]]:
    """The ports `triadcal ports` lists, each with its description and hardware id."""
    return [(port.device, f"{port.description} [{port.hwid}]") for port in ports.serial_ports()]


def can_interfaces() -> list[tuple[str, str]]:
    import can

    return [(name, "") for name in sorted(can.VALID_INTERFACES)]


def can_channels(interface: str) -> list[tuple[str, str]]:
    """Channels python-can detects on one interface (probing every interface takes seconds)."""
    import can

    try:
        return [(str(c["channel"]), "") for c in can.detect_available_configs(interfaces=[interface])]
    except Exception:  # noqa: BLE001 - a missing vendor library just means no channels to offer
        return []


def unset_text(setting: Setting) -> str:
    """What an optional setting left unset means, from its doc's "none: the preset's"."""
    meaning = re.search(r"\bnone:?\s+(.+)$", setting.doc)
    return f"not set: {meaning.group(1)}" if meaning else "not set"


class _Number(QDoubleSpinBox):
    """Six decimals to edit with, none of them trailing zeros to read: 1000 Hz, 4.8876 mV."""

    def textFromValue(self, value: float) -> str:
        return f"{value:.6f}".rstrip("0").rstrip(".")


class _ListedCombo(QComboBox):
    """An editable drop-down whose list is asked for when it opens (ports come and go); an empty
    list shows one item, greyed, saying so. `listed` gives the number found after each listing."""

    listed = Signal(int)

    def __init__(self, listing: Listing, none_found: str):
        super().__init__()
        self.setEditable(True)
        self._listing = listing
        self._none_found = none_found

    def relist(self) -> None:
        current = self.currentText()
        found = self._listing()
        self.blockSignals(True)
        self.clear()
        for value, what in found:
            self.addItem(value)
            self.setItemData(self.count() - 1, what or None, Qt.ToolTipRole)
        if not found:
            self.addItem(self._none_found)
            self.model().item(0).setEnabled(False)
        self.setCurrentText(current)
        self.blockSignals(False)
        self.listed.emit(len(found))

    def showPopup(self) -> None:
        self.relist()
        super().showPopup()


class _Field:
    """One setting's editor in its row (with "..." for a file, Refresh for a serial port and
    "none" for an optional setting): `read()` gives the value as typed (checked by the caller)."""

    def __init__(self, setting: Setting, value: Any, on_edit: Callable[[], None],
                 interface: Callable[[], str]):
        self.setting = setting
        self.editor = self._editor(setting, value, on_edit, interface)
        self.editor.setToolTip(setting.doc)
        self.none = QCheckBox("none") if setting.optional else None
        self.port_hint: QLabel | None = None
        self.unset: QLineEdit | None = None  # what an optional setting shows while unset
        self._stack: QStackedWidget | None = None
        self.widget = QWidget()
        column = QVBoxLayout(self.widget)
        column.setContentsMargins(0, 0, 0, 0)
        row = QHBoxLayout()
        column.addLayout(row)
        row.addWidget(self._shown_or_unset(value), 1)
        if setting.kind == "file":
            browse = QPushButton("...")
            browse.setToolTip(f"choose the file for {setting.title()}")
            browse.clicked.connect(lambda: self._browse(on_edit))
            row.addWidget(browse)
        if setting.kind == "serial-port":
            self._add_port_listing(row, column)
        if self.none is not None:
            self.none.setToolTip(f"{setting.title()} not set: {setting.doc}")
            self.none.setChecked(value is None)
            self.none.toggled.connect(lambda checked: (self._show_unset(checked), on_edit()))
            row.addWidget(self.none)

    def _shown_or_unset(self, value: Any) -> QWidget:
        """The editor, or for an optional setting the editor and in its place while unset an
        empty box saying what unset means (a greyed value would read as the setting)."""
        if self.none is None:
            return self.editor
        self.unset = QLineEdit()
        self.unset.setReadOnly(True)
        self.unset.setFocusPolicy(Qt.NoFocus)
        self.unset.setPlaceholderText(unset_text(self.setting))
        palette = self.unset.palette()  # greyed with the form when it is (connected), as a value would be
        palette.setColor(QPalette.Disabled, QPalette.PlaceholderText, palette.color(QPalette.Disabled, QPalette.Text))
        self.unset.setPalette(palette)
        self.unset.setToolTip(f"{self.setting.doc}\n(untick 'none' to set a value)")
        self._stack = QStackedWidget()
        self._stack.addWidget(self.editor)
        self._stack.addWidget(self.unset)
        self._show_unset(value is None)
        return self._stack

    def _show_unset(self, unset: bool) -> None:
        assert self._stack is not None
        self._stack.setCurrentWidget(self.unset if unset else self.editor)

    def _add_port_listing(self, row: QHBoxLayout, column: QVBoxLayout) -> None:
        """Refresh beside the ports lists them again; the hint below says when there are none."""
        assert isinstance(self.editor, _ListedCombo)
        combo, hint = self.editor, QLabel(NO_PORTS)
        hint.setWordWrap(True)
        column.addWidget(hint)
        self.port_hint = hint
        combo.listed.connect(lambda found: hint.setVisible(found == 0))
        refresh = QPushButton("Refresh")
        refresh.setToolTip("list this computer's serial ports again (as `triadcal ports` does)")
        refresh.clicked.connect(combo.relist)
        row.addWidget(refresh)
        combo.relist()

    def unset_shown(self) -> bool:
        return self._stack is not None and self._stack.currentWidget() is self.unset

    def _editor(self, s: Setting, value: Any, on_edit, interface) -> QWidget:
        shown = s.default if value is None else value
        if s.choices:
            combo = QComboBox()
            combo.addItems([str(c) for c in s.choices])
            combo.setCurrentText(str(shown if shown is not None else s.choices[0]))
            combo.currentTextChanged.connect(on_edit)
            return combo
        if s.kind == "int":
            spin = QSpinBox()
            spin.setRange(max(int(s.minimum if s.minimum is not None else -INT_LIMIT), -INT_LIMIT),
                          min(int(s.maximum if s.maximum is not None else INT_LIMIT), INT_LIMIT))
            spin.setValue(int(shown or 0))
            spin.valueChanged.connect(on_edit)
            return self._with_unit(spin, s)
        if s.kind == "float":
            spin = _Number()
            spin.setDecimals(6)
            spin.setRange(s.minimum if s.minimum is not None else -1e12, s.maximum if s.maximum is not None else 1e12)
            spin.setValue(float(shown or 0.0))
            spin.valueChanged.connect(on_edit)
            return self._with_unit(spin, s)
        if s.kind == "bool":
            box = QCheckBox()
            box.setChecked(bool(shown))
            box.toggled.connect(on_edit)
            return box
        if s.kind in ("serial-port", "can-interface", "can-channel"):
            listing = {"serial-port": serial_ports, "can-interface": can_interfaces,
                       "can-channel": lambda: can_channels(interface())}[s.kind]
            none_found = {"serial-port": "no serial ports found", "can-interface": "no interfaces",
                          "can-channel": "no channels detected on this interface"}[s.kind]
            combo = _ListedCombo(listing, none_found)
            combo.setCurrentText(str(shown or ""))
            combo.lineEdit().setPlaceholderText(s.doc)
            combo.currentTextChanged.connect(on_edit)
            return combo
        line = QLineEdit(", ".join(f"{v:g}" for v in shown) if s.kind == "floats" and shown else str(shown or ""))
        line.setPlaceholderText(s.allowed() if s.kind == "floats" else s.doc)
        line.textChanged.connect(on_edit)
        return line

    @staticmethod
    def _with_unit(spin: QSpinBox | QDoubleSpinBox, s: Setting) -> QWidget:
        if s.unit:
            spin.setSuffix(f" {s.unit}")
        return spin

    def _browse(self, on_edit) -> None:
        path, _ = QFileDialog.getOpenFileName(self.widget, f"{self.setting.title()}: {self.setting.doc}")
        if path:
            self.editor.setText(path)
            on_edit()

    def read(self) -> Any:
        """The value shown, checked; SettingsError if the setting does not take it."""
        s, e = self.setting, self.editor
        if self.none is not None and self.none.isChecked():
            return s.check(None)
        if isinstance(e, QComboBox) and s.choices:
            return s.choices[e.currentIndex()]
        if isinstance(e, (QSpinBox, QDoubleSpinBox)):
            return s.check(e.value())
        if isinstance(e, QCheckBox):
            return s.check(e.isChecked())
        text = e.currentText() if isinstance(e, QComboBox) else e.text()
        return s.parse(text) if s.kind == "floats" else s.check(text)


class SettingsForm(QWidget):
    """The form of one device's settings; `edited` is emitted after every edit the schema takes."""

    edited = Signal(str, object)  # setting name, checked value
    refused = Signal(str, str)  # setting name, the one-line reason

    def __init__(self, parent=None):
        super().__init__(parent)
        self._fields: dict[str, _Field] = {}
        self._rows = QFormLayout()
        self.problem = QLabel("")
        self.problem.setStyleSheet("color: #c0392b;")
        self.problem.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.addLayout(self._rows)
        layout.addWidget(self.problem)
        layout.addStretch(1)

    def show_schema(self, schema: SettingsSchema, values: dict[str, Any]) -> None:
        """Editors for every setting a person can fill in ("object" ones are the app's)."""
        while self._rows.rowCount():
            self._rows.removeRow(0)
        self._fields.clear()
        self.problem.setText("")
        for setting in schema:
            if setting.kind == "object":
                continue
            field = _Field(setting, values.get(setting.name, setting.default),
                           lambda *_, name=setting.name: self._on_edit(name), self._interface)
            label = QLabel(setting.title())
            label.setToolTip(f"{setting.name}: {setting.doc}" if setting.doc else setting.name)
            label.setBuddy(field.editor)
            self._rows.addRow(label, field.widget)
            self._fields[setting.name] = field

    def _interface(self) -> str:
        field = self._fields.get("interface")
        return field.editor.currentText() if field is not None else "virtual"

    def _on_edit(self, name: str) -> None:
        field = self._fields[name]
        try:
            value = field.read()
        except SettingsError as exc:
            field.editor.setStyleSheet(INVALID_STYLE)
            self.problem.setText(str(exc))
            self.refused.emit(name, str(exc))
            return
        field.editor.setStyleSheet("")
        self.problem.setText("")
        self.edited.emit(name, value)

    def values(self) -> dict[str, Any]:
        """The values shown that the schema takes, by name."""
        out = {}
        for name, field in self._fields.items():
            try:
                out[name] = field.read()
            except SettingsError:
                continue
        return out

    def editor(self, name: str) -> QWidget:
        return self._fields[name].editor
