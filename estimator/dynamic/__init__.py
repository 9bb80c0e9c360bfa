"""The dynamic method (METHOD.md section 5): the seed's Kalman filter, streaming."""
from .calibrator import DynamicCalibrator, DynamicOptions, DynamicSnapshot, calibrate_dynamic
from .history import EstimateHistory

__all__ = ["DynamicCalibrator", "DynamicOptions", "DynamicSnapshot", "EstimateHistory", "calibrate_dynamic"]
