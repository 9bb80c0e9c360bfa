"""The session: a calibration run driven from start to finish, Qt-free."""
