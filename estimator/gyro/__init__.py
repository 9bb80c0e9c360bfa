"""The gyro triad on the same stand (METHOD.md section 11): its model, simulator, run columns, result and methods."""
