"""Acquisition: both device streams on one time base, angles at the accelerometer's sample times."""
