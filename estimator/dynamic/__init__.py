"""The dynamic method (METHOD.md section 5): the seed's Kalman filter, streaming."""
from .calibrator import DynamicCalibrator, DynamicOptions, DynamicSnapshot, calibrate_dynamic
from .track import EstimateTrack, Regime

__all__ = ["DynamicCalibrator", "DynamicOptions", "DynamicSnapshot", "EstimateTrack", "Regime", "calibrate_dynamic"]
