"""The package's data (device profiles, trajectories, EDS files, fixtures, the icon), through importlib.resources."""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from triadcal import require_import_root

require_import_root(__name__)


def resource_dir(*parts: str) -> Path:
    """A folder of the package's data. A wheel installs unzipped, so the folder is a real one
    (the profile and trajectory readers glob and open paths)."""
    return Path(str(files(__name__).joinpath(*parts)))
