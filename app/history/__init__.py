"""The history of calibrations, per module: SQLite by default, PostgreSQL shared by a lab."""
from .errors import HistoryError, ServerUnreachable
from .store import HistoryStore, Record, Stored, StoredCalibration
from .target import Target, parse_target, station_name

__all__ = ["HistoryError", "HistoryStore", "Record", "ServerUnreachable", "Stored", "StoredCalibration", "Target",
           "parse_target", "station_name"]
