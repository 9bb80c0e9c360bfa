"""Typed settings: what a Setting takes and refuses (one line naming it and what it takes), text
parsed as the command line gives it, a plain dict of defaults read as a schema, and every
built-in device declaring a doc for each setting."""
import pytest

from triadcal.plugins.api import SettingsError
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.settings import Setting, SettingsSchema

RATE = Setting("rate_hz", 100.0, "sample rate", unit="Hz", minimum=1.0, maximum=1000.0)
NODE = Setting("node", 0x21, "node id", minimum=1, maximum=127)
AXIS = Setting("axis", "y", "the axis along y2", choices=("x", "y"))
ERRORS = Setting("errors", None, "dpsi, dtheta; none: the preset's", "floats", unit="arcmin", length=2, optional=True)
SCHEMA = SettingsSchema.of(RATE, NODE, AXIS, ERRORS, Setting("fast", False, "skip the settle"))


def test_values_are_checked_and_given_their_type():
    assert SCHEMA.resolve({"rate_hz": 200, "node": 5.0, "errors": (1, 2)}) == \
        {"rate_hz": 200.0, "node": 5, "axis": "y", "errors": [1.0, 2.0], "fast": False}
    assert isinstance(SCHEMA.resolve({"rate_hz": 200})["rate_hz"], float)
    channel = Setting("channel", "can0", "the CAN interface's channel", "can-channel")
    assert channel.check(0) == 0 and channel.check("PCAN_USBBUS1") == "PCAN_USBBUS1"


@pytest.mark.parametrize("overrides,message", [
    ({"rate_hz": 0.5}, "setting 'rate_hz' = 0.5: below 1; it takes a number 1..1000 Hz"),
    ({"rate_hz": "fast"}, "setting 'rate_hz' = 'fast': not allowed; it takes a number 1..1000 Hz"),
    ({"rate_hz": True}, "setting 'rate_hz' = True: not allowed"),
    ({"rate_hz": None}, "setting 'rate_hz' = None: must be set; it takes a number 1..1000 Hz"),
    ({"node": 200}, "setting 'node' = 200: above 127; it takes an integer 1..127"),
    ({"node": 2.5}, "setting 'node' = 2.5: not an integer"),
    ({"axis": "z"}, "setting 'axis' = 'z': not allowed; it takes one of x, y"),
    ({"errors": [1.0]}, "setting 'errors' = [1.0]: not allowed; it takes 2 numbers arcmin, or none"),
    ({"fast": "yes"}, "setting 'fast' = 'yes': not allowed; it takes true or false"),
    ({"colour": "red", "size": 1}, "no setting(s) colour, size; it takes axis, errors, fast, node, rate_hz"),
])
def test_what_a_setting_refuses_is_one_line_naming_it_and_what_it_takes(overrides, message):
    with pytest.raises(SettingsError) as raised:
        SCHEMA.resolve(overrides)
    assert str(raised.value).startswith(message) and "\n" not in str(raised.value)


def test_text_is_parsed_as_the_command_line_gives_it():
    assert SCHEMA.parse({"rate_hz": "250", "node": "0x22", "axis": "x", "errors": "1.5, -2", "fast": "yes"}) == \
        {"rate_hz": 250.0, "node": 0x22, "axis": "x", "errors": [1.5, -2.0], "fast": True}
    assert SCHEMA.parse({"errors": "none"}) == {"errors": None} == SCHEMA.parse({"errors": ""})
    assert Setting("delimiter", ",", "csv separator").parse(" ") == " "  # text keeps its spaces
    with pytest.raises(SettingsError, match=r"setting 'node' = 'twelve': not allowed; it takes an integer 1..127"):
        SCHEMA.parse({"node": "twelve"})


def test_a_plain_dict_of_defaults_is_a_schema_typed_by_its_defaults():
    schema = SettingsSchema.from_defaults({"url": "", "baudrate": 9600, "gain": 1.0, "offset": None})
    assert [s.kind for s in schema] == ["text", "int", "float", "object"]
    assert schema.resolve({"gain": 2}) == {"url": "", "baudrate": 9600, "gain": 2.0, "offset": None}
    with pytest.raises(SettingsError, match="setting 'baudrate' = 'fast'"):
        schema.resolve({"baudrate": "fast"})


def test_a_schema_refuses_its_own_bad_defaults_and_names_twice():
    with pytest.raises(SettingsError, match="setting 'rate' = 0.0: below 1"):
        Setting("rate", 0.0, "", minimum=1.0)
    with pytest.raises(ValueError, match="settings named twice: node"):
        SettingsSchema.of(NODE, NODE)


def test_every_built_in_device_documents_each_setting_with_a_type():
    registry = load_plugins(disabled=()).registry
    for kind in registry.all():
        undocumented = [s.name for s in kind.schema if not s.doc]
        assert not undocumented, f"{kind.kind} '{kind.name}': no doc for {', '.join(undocumented)}"


def test_every_shipped_profiles_settings_are_taken_by_its_devices():
    from triadcal.app.session.profile import PROFILE_DIR, load_profile

    registry = load_plugins(disabled=()).registry
    for path in sorted(PROFILE_DIR.glob("*.json")):
        for kind, choice in load_profile(str(path)).devices.items():
            checked = registry.get(kind, choice.device).resolve(choice.settings)  # a SettingsError names a bad one
            assert {name: checked[name] for name in choice.settings} == choice.settings, (path.name, kind)


def test_a_settings_title_is_its_label_or_its_name_in_words_then_its_unit():
    assert RATE.title() == "Rate, Hz"  # the unit's suffix is not said twice
    assert Setting("peak_acc_deg_s2", 1.0, "", unit="deg/s2").title() == "Peak acc, deg/s2"
    assert Setting("peak_acc_deg_s2", 1.0, "", unit="deg/s2", label="Peak acceleration").title() == \
        "Peak acceleration, deg/s2"
    assert NODE.title() == "Node" and ERRORS.title() == "Errors, arcmin"
    assert Setting("max_corrupt_lines", 0, "").title() == "Max corrupt lines"
    assert Setting("hz", 1.0, "", unit="Hz").title() == "Hz, Hz"  # nothing left to strip: the name stays
    assert SettingsSchema.from_defaults({"sample_rate_hz": 1.0})["sample_rate_hz"].title() == "Sample rate hz"


def test_every_built_in_settings_title_reads_as_words():
    """No key left raw in a form: no underscore, and no unit left in the words (a key's
    unit suffix goes with a declared unit, which the title then names once)."""
    unit_words = {"hz", "s", "ms", "mg", "deg", "arcmin", "arcsec", "ppm", "bd"}
    registry = load_plugins(disabled=()).registry
    for kind in registry.all():
        for s in kind.schema:
            words = s.title().removesuffix(f", {s.unit}") if s.unit else s.title()
            where = f"{kind.kind} '{kind.name}' {s.name}: {s.title()!r}"
            assert "_" not in words.replace("RAW_IMU", "") and words[0].isupper(), where
            assert not unit_words & set(words.lower().split()), where
