"""The local history of calibrations: every calibration file stored in SQLite, per module."""
from .store import HistoryError, HistoryStore, StoredCalibration

__all__ = ["HistoryError", "HistoryStore", "StoredCalibration"]
