"""Help > About and Help > Documentation: the versions a fault report needs, and where the docs are."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import PySide6
from PySide6.QtCore import QUrl, qVersion

from triadcal import __version__

# The docs of a checkout; an installed wheel carries none.
CHECKOUT_DOCS = Path(__file__).resolve().parents[2] / "docs" / "gui.md"


def versions_text(plugins) -> str:
    """triadcal, Qt, PySide6, numpy and every plugin with its version and status."""
    lines = [f"triadcal {__version__}", f"Qt {qVersion()} (PySide6 {PySide6.__version__})", f"numpy {np.__version__}",
             "", "plugins:"]
    lines += [f"  {s.name} {s.version or '?'}: {s.status}" for s in plugins.statuses] or ["  none"]
    return "\n".join(lines)


def docs_url() -> QUrl | None:
    """The checkout's docs/gui.md, or None when triadcal runs from a wheel (which ships no docs)."""
    return QUrl.fromLocalFile(str(CHECKOUT_DOCS)) if CHECKOUT_DOCS.exists() else None
