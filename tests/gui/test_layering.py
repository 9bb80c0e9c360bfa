"""Every module of the session layer (app/session) imports without Qt, and nothing outside app/gui imports app.gui."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SESSION = sorted(f"triadcal.app.session.{p.stem}" for p in (ROOT / "app" / "session").glob("*.py")
                 if p.stem != "__init__")
QT_FREE = [*SESSION, "triadcal.estimator.requirements"]


def test_qt_free_modules_import_no_qt():
    assert "triadcal.app.session.jobs" in SESSION  # the glob found the session layer
    code = ("import sys; " + "; ".join(f"import {m}" for m in QT_FREE)
            + "; bad = [m for m in sys.modules if m.startswith(('PySide6', 'pyqtgraph'))]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_only_the_gui_and_its_command_import_app_gui():
    offenders = []
    for path in [*ROOT.glob("estimator/**/*.py"), *ROOT.glob("plugins/**/*.py"), *ROOT.glob("app/**/*.py")]:
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("app/gui/") or rel == "app/commands/gui.py":
            continue
        text = path.read_text()
        if "triadcal.app.gui" in text or "from triadcal.app import gui" in text:
            offenders.append(rel)
    assert offenders == []
