"""Screenshots of the Devices panel's settings form (docs/plugins.md).

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_device_panel_screenshots.py

Saves docs/screenshots/devices-typed-settings.png (the stream module of the ADXL355 profile,
its serial port listed as this computer has them) and devices-settings-inline-error.png (the
simulated stand, its errors given two numbers of the four it takes).
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

# The window's remembered state (QSettings) in a folder of its own, not the user's.
os.environ["TRIADCAL_HOME"] = tempfile.mkdtemp(prefix="triadcal-shots-home-")
from PySide6.QtCore import QEventLoop, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

OUT = Path(__file__).resolve().parent
SIZE = (480, 1000)


def shot(widget, name: str) -> None:
    loop = QEventLoop()
    QTimer.singleShot(300, loop.quit)  # layouts settle
    loop.exec()
    widget.grab().save(str(OUT / f"{name}.png"))
    print("saved", OUT / f"{name}.png")


def main() -> int:
    from triadcal.app.gui.device_panel import DevicePanel
    from triadcal.app.session.profile import load_profile
    from triadcal.plugins.manager import load_plugins
    from triadcal.resources import resource_dir

    QApplication.instance() or QApplication(sys.argv[:1])
    registry = load_plugins(discover=True).registry
    stream = DevicePanel(registry, load_profile(str(resource_dir("profiles") / "stream-adxl355.json")))
    stream.resize(*SIZE)
    stream.show()
    stream.kind_shown.setCurrentText("module")
    shot(stream, "devices-typed-settings")
    sim = DevicePanel(registry, load_profile("sim"))
    sim.resize(*SIZE)
    sim.show()
    form = sim.settings
    form._fields["stand_arcmin"].none.setChecked(False)
    form.editor("stand_arcmin").setText("1, 2")
    shot(sim, "devices-settings-inline-error")
    return 0


if __name__ == "__main__":
    sys.exit(main())
