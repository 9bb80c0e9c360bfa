"""The `module_stream` plugin's hook: the configurable stream module and its settings.

The settings describe the board's stream (docs/protocols/stream.md); a profile in
resources/profiles/ holds them for one board (stream-arduino-csv, stream-adxl355)."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import baudrate_setting, timeout_setting, url_setting

from .protocol import CHECKSUMS, FORMATS, TIME_UNITS

SETTINGS = SettingsSchema.of(
    url_setting(), baudrate_setting(115200),
    Setting("format", "csv", "csv: delimiter-separated lines; regex: lines matched by `pattern`; binary: frames",
            choices=FORMATS),
    Setting("fields", "t,wx,wy,wz", "the csv columns or frame values in order: t, seq, wx, wy, wz, temp (deg C), "
                                         "gx, gy, gz (gyro), _ (skip)"),
    Setting("delimiter", ",", "csv: the field separator (\\t for a tab, a space for aligned columns)"),
    Setting("pattern", "", "regex: a regular expression with named groups wx, wy, wz (and t, seq, temp, gx, gy, gz)"),
    Setting("frame", "", "binary: a Python struct format of one frame's values, e.g. <Ihhh (3s: a packed int)",
            label="Frame format"),
    Setting("sync", "", "binary: the sync bytes that start each frame, in hex (AA 55); empty: none",
            label="Sync bytes"),
    Setting("checksum", "none", "binary: the checksum after the values (in the frame's byte order)",
            choices=CHECKSUMS),
    Setting("packed_bits", 0, "binary: bits of each packed 3s value (20 for the ADXL355); 0: no packed values",
            minimum=0, maximum=24, label="Bits per packed value"),
    Setting("time_unit", "s", "unit of the t field", choices=tuple(TIME_UNITS)),
    Setting("seq_modulus", 65536, "seq: where the sample counter wraps", minimum=2, maximum=2**64,
            label="Sequence wraps at"),
    Setting("sample_rate_hz", 100.0, "the board's nominal sample rate", unit="Hz", minimum=0.1, maximum=100_000.0),
    Setting("unit", "counts", "the unit of the outputs once scaled", choices=("counts", "mV"), label="Output unit"),
    Setting("scale", 1.0, "nominal scale: one raw value in `unit` (mV per ADC count, 1 for counts)",
            minimum=1e-12, maximum=1e12, label="Nominal scale"),
    Setting("gyro_scale_dps", 1.0, "gx, gy, gz: deg/s per raw gyro value (1 for a board that prints deg/s)",
            minimum=1e-12, maximum=1e12, label="Gyro scale"),
    Setting("start_command", "", "text sent on start (\\n for a line end); empty: the board just streams"),
    Setting("stop_command", "", "text sent on stop; empty: none"),
    timeout_setting("how long the stream may stay silent before the module counts as lost"),
    Setting("max_garbage", 10, "lines or frames that do not decode tolerated before the stream ends",
            minimum=0, maximum=1_000_000, label="Bad lines or frames tolerated"))


def _command(text: str) -> bytes:
    return text.encode("latin-1", "replace").decode("unicode_escape").encode("latin-1")


def create(settings: dict, context):
    from triadcal.plugins.wire import DeviceTimeSync

    from .driver import StreamModule
    from .protocol import StreamFormat

    return StreamModule(settings["url"], StreamFormat.from_settings(settings),
                        sample_rate_hz=settings["sample_rate_hz"], unit=settings["unit"], scale=settings["scale"],
                        gyro_scale_dps=settings["gyro_scale_dps"],
                        baudrate=settings["baudrate"], seq_modulus=settings["seq_modulus"],
                        start_command=_command(settings["start_command"]),
                        stop_command=_command(settings["stop_command"]), timeout_s=settings["timeout_s"],
                        max_garbage=settings["max_garbage"],
                        # the board's clock is its own (since its power-on), not the stand's: its own offset
                        time_sync=DeviceTimeSync(context.clock))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_module("stream", create, settings=SETTINGS,
                        description="A board that prints sample lines or sends fixed binary frames, as its "
                                    "settings describe (csv, regex, struct), on any pyserial URL")
