"""triadcal: calibrate a triad of MEMS accelerometers on a two-axis rotary stand.

The one import root of the installed distribution. The repository keeps its folders at
the top (app/, plugins/, estimator/, resources/); the build maps them to
`triadcal.app`, `triadcal.plugins`, `triadcal.estimator` and `triadcal.resources`.
"""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("triadcal")  # the one place it is set is pyproject.toml
except PackageNotFoundError:  # pragma: no cover - only a source tree that was never installed
    __version__ = "0+unknown"


def require_import_root(name: str) -> None:
    """Refuse a top-level folder imported by its bare name (`import estimator` with the checkout's
    root on sys.path): it would be a second package beside triadcal.estimator, with a second copy of
    every class in it, so that isinstance and except fail between the two."""
    if not name.startswith(f"{__name__}."):
        raise ImportError(f"import {__name__}.{name}, not {name}: the checkout's {name}/ folder is installed "
                          f"as {__name__}.{name} (pip install -e . from the checkout)")
