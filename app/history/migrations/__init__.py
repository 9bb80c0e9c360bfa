"""Alembic migrations of the history database, run by triadcal.app.history.migrate (no alembic.ini)."""
