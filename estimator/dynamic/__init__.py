"""The dynamic method (METHOD.md section 5): the seed's Kalman filter, streaming."""
from .calibrator import DynamicCalibrator, DynamicOptions, DynamicSnapshot, TimingError, calibrate_dynamic
from .track import EstimateTrack, Regime

__all__ = ["DynamicCalibrator", "DynamicOptions", "DynamicSnapshot", "EstimateTrack", "Regime", "TimingError",
           "calibrate_dynamic"]
