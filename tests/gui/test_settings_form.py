"""The Devices panel's settings form, drawn from each device's schema: typed editors with units and
choices, inline validation by the same schema as the command line, and the values it takes
going into the connection's choices."""
import json

import pytest
from PySide6.QtWidgets import QCheckBox, QComboBox, QDoubleSpinBox, QFormLayout, QLineEdit, QSpinBox

import triadcal.plugins.level_manual.plugin as level_manual_plugin
import triadcal.plugins.module_stream.plugin as stream_plugin
import triadcal.plugins.sim.plugin as sim_plugin
import triadcal.plugins.stand_canopen.plugin as canopen_plugin
from triadcal.app.gui.device_panel import DevicePanel
from triadcal.app.session.profile import load_profile
from triadcal.plugins.manager import load_plugins
from triadcal.resources import resource_dir

SCREENSHOT = "/tmp/settings-form-{}.png"


@pytest.fixture
def panel(qtbot):
    plugins = load_plugins(discover=False, extra={"sim": sim_plugin, "level_manual": level_manual_plugin,
                                                  "module_stream": stream_plugin, "stand_canopen": canopen_plugin})
    widget = DevicePanel(plugins.registry, load_profile(str(resource_dir("profiles") / "stream-adxl355.json")))
    qtbot.addWidget(widget)
    widget.resize(460, 900)
    widget.show()
    return widget


def test_the_stream_modules_form_has_typed_editors_from_the_profile(panel):
    panel.kind_shown.setCurrentText("module")
    form = panel.settings
    assert isinstance(form.editor("format"), QComboBox) and form.editor("format").currentText() == "binary"
    assert [form.editor("checksum").itemText(i) for i in range(form.editor("checksum").count())] == \
        ["none", "crc16-ccitt", "crc8", "sum8"]
    baud = form.editor("baudrate")
    assert isinstance(baud, QSpinBox) and baud.value() == 921600 and baud.suffix() == " Bd"
    assert (baud.minimum(), baud.maximum()) == (300, 12_000_000)
    rate = form.editor("sample_rate_hz")
    assert isinstance(rate, QDoubleSpinBox) and rate.value() == 1000.0 and rate.suffix() == " Hz"
    assert form.editor("url").isEditable() and form.editor("url").currentText() == "/dev/ttyUSB1"
    rate.setValue(500.0)
    assert panel.choices()["module"].settings["sample_rate_hz"] == 500.0
    assert panel.status.text() == "module setting: Sample rate, Hz = 500.0"
    panel.grab().save(SCREENSHOT.format("stream"))


def test_a_value_the_schema_refuses_is_marked_named_and_not_taken(panel):
    panel.combos["stand"].setCurrentText("sim")
    form = panel.settings
    errors = form.editor("stand_arcmin")
    assert isinstance(errors, QLineEdit)
    none = form._fields["stand_arcmin"].none
    assert isinstance(none, QCheckBox) and none.isChecked() and not errors.isVisible()
    none.setChecked(False)
    assert errors.isVisible()
    errors.setText("1, 2")
    assert "#c0392b" in errors.styleSheet()
    assert form.problem.text() == ("setting 'stand_arcmin' = [1.0, 2.0]: not allowed; "
                                   "it takes 4 numbers -600..600 arcmin, or none")
    assert panel.choices()["stand"].settings["stand_arcmin"] is None  # the last value the schema took
    errors.setText("3, -2, 1, 5")
    assert form.problem.text() == "" and errors.styleSheet() == ""
    assert panel.choices()["stand"].settings["stand_arcmin"] == [3.0, -2.0, 1.0, 5.0]
    panel.grab().save(SCREENSHOT.format("sim"))


def test_can_interfaces_are_python_cans_and_node_ids_are_bounded(panel):
    panel.combos["stand"].setCurrentText("stand-canopen")
    form = panel.settings
    interface = form.editor("interface")
    interface.showPopup()
    listed = [interface.itemText(i) for i in range(interface.count())]
    interface.hidePopup()
    assert "socketcan" in listed and "virtual" in listed and interface.currentText() == "socketcan"
    node = form.editor("node_lambda1")
    assert (node.minimum(), node.maximum(), node.value()) == (1, 127, 0x21)
    assert json.dumps(panel.choices()["stand"].settings) is not None  # a profile stores them as JSON
    panel.grab().save(SCREENSHOT.format("canopen"))


def labels(form) -> dict[str, tuple[str, str]]:
    """Each row's label text and tooltip, by setting name (the editor's row)."""
    rows = form._rows
    out = {}
    for row in range(rows.rowCount()):
        label = rows.itemAt(row, QFormLayout.LabelRole).widget()
        field = rows.itemAt(row, QFormLayout.FieldRole).widget()
        name = next(n for n, f in form._fields.items() if f.widget is field)
        out[name] = (label.text(), label.toolTip())
    return out


def test_rows_are_named_in_words_with_their_unit_and_keep_the_key_as_tooltip(panel):
    panel.kind_shown.setCurrentText("module")
    shown = labels(panel.settings)
    assert shown["sample_rate_hz"][0] == "Sample rate, Hz"
    assert shown["baudrate"][0] == "Baud rate, Bd"
    assert shown["timeout_s"][0] == "Timeout, s"
    assert shown["max_garbage"][0] == "Bad lines or frames tolerated"  # a label: "Max garbage" says little
    assert shown["format"][0] == "Format"  # no unit, no comma
    assert shown["sample_rate_hz"][1] == "sample_rate_hz: the board's nominal sample rate"
    assert all(tip.startswith(f"{name}: ") for name, (_text, tip) in shown.items())


def test_an_unset_optional_setting_shows_what_unset_means_not_a_value(panel):
    panel.combos["stand"].setCurrentText("sim")
    form = panel.settings
    field = form._fields["sample_rate_hz"]
    assert field.none.isChecked() and field.unset_shown()
    assert field.unset.text() == "" and field.unset.placeholderText() == "not set: the preset's"
    assert field.unset.isVisible() and not form.editor("sample_rate_hz").isVisible()
    assert form._fields["fault_at_s"].unset.placeholderText() == "not set: never"
    assert form._fields["lambda1_range_deg"].unset.placeholderText() == "not set: unlimited rotation"
    assert panel.choices()["stand"].settings.get("sample_rate_hz") is None  # the default: unset
    field.none.setChecked(False)  # the value the editor held, now shown and taken
    assert form.editor("sample_rate_hz").isVisible() and not field.unset.isVisible()
    form.editor("sample_rate_hz").setValue(250.0)
    assert panel.choices()["stand"].settings["sample_rate_hz"] == 250.0
    field.none.setChecked(True)
    assert field.unset_shown() and panel.choices()["stand"].settings["sample_rate_hz"] is None
    assert panel.status.text() == "stand setting: Sample rate, Hz = not set"
    seed = form._fields["seed"]
    assert not seed.unset_shown() and form.editor("seed").isVisible()  # set in the profile: its value
