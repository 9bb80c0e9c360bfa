"""The local history of calibrations: every calibration file stored in SQLite, per module."""
from .paths import default_db_path
from .store import HistoryError, HistoryStore, StoredCalibration

__all__ = ["HistoryError", "HistoryStore", "StoredCalibration", "default_db_path"]
