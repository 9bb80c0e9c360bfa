"""The serial inclinometer as a LevelInput: averages a few tilt readings of one axis."""
from __future__ import annotations

import math
import time

import numpy as np

from triadcal.estimator.model import LevelCheck
from triadcal.plugins.api import DeviceContext, DeviceError, DeviceInfo, DeviceTimeout, LevelInput, ProtocolError
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import baudrate_setting, open_serial_url, timeout_setting, url_setting, write_port

from . import protocol as p

NAME = "level-serial"
SETTINGS = SettingsSchema.of(
    url_setting(), baudrate_setting(9600),
    Setting("axis", "y", "the inclinometer axis that lies along the platter's y2 axis", choices=p.AXES,
            label="Inclinometer axis"),
    Setting("sign", 1.0, "how the inclinometer is mounted: +1, or -1 when turned round", choices=(1.0, -1.0),
            label="Mounting sign"),
    Setting("zero_arcmin", 0.0, "the inclinometer's own zero offset", unit="arcmin", minimum=-600.0, maximum=600.0,
            label="Zero offset"),
    Setting("samples", 10, "readings averaged", minimum=1, maximum=10_000, label="Readings averaged"),
    Setting("sigma_arcmin", 0.5, "the instrument's accuracy (1-sigma)", unit="arcmin", minimum=0.001, maximum=600.0,
            label="Accuracy (1 sigma)"),
    timeout_setting("how long a reply may take"))


class SerialLevel(LevelInput):
    """Opens the link for each reading and closes it after: a level is read once per run.
    `settings` are the schema's, checked (SETTINGS.resolve)."""

    def __init__(self, settings: dict, context: DeviceContext, open_port=open_serial_url):
        self.settings = dict(settings)
        self.info = DeviceInfo("level", "level_serial", model="serial inclinometer")
        self._open_port = open_port

    def read_level(self) -> LevelCheck:
        s = self.settings
        port = self._open_port(s["url"], int(s["baudrate"]), NAME)
        try:
            ident = self._ask(port, "ID", p.parse_reply)
            self.info = DeviceInfo("level", "level_serial", ident.get("model", ""), ident.get("serial", ""),
                                   ident.get("fw", ""))
            tilts = [self._ask(port, "RD", lambda line, _: p.parse_tilt(line)) for _ in range(int(s["samples"]))]
        finally:
            port.close()
        degrees = np.array([getattr(t, f"{s['axis']}_deg") for t in tilts])
        value = s["sign"] * 60.0 * float(degrees.mean()) - s["zero_arcmin"]
        scatter = 60.0 * float(degrees.std(ddof=1)) / math.sqrt(len(degrees)) if len(degrees) > 1 else 0.0
        return LevelCheck(value, math.hypot(s["sigma_arcmin"], scatter))

    def _ask(self, port, command: str, parse):
        write_port(port, p.encode_query(command), NAME)
        deadline = time.monotonic() + self.settings["timeout_s"]
        line = b""
        while not line.endswith(b"\n"):
            if time.monotonic() > deadline:
                raise DeviceTimeout(f"{NAME}: no reply to {command} within {self.settings['timeout_s']:g} s")
            try:
                line += port.read_until(b"\n")
            except OSError as exc:  # pyserial's SerialException is an OSError
                raise DeviceError(f"{NAME}: reading the link failed ({exc})") from None
            if len(line) > 1024:
                raise ProtocolError(f"{NAME}: reply to {command} longer than 1024 bytes")
        return parse(line, command)
