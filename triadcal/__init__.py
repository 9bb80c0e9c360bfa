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
