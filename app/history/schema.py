"""The history's tables as they are at the newest migration (the queries' view of them).

The migrations in migrations/versions/ build these tables step by step; this module must
match their result (tests/history/test_migrations.py compares the two). Columns added by a
migration are nullable (SQLite adds no NOT NULL column without a default); the store always
fills them.
"""
from __future__ import annotations

from sqlalchemy import JSON, Column, Float, ForeignKey, Index, Integer, MetaData, Table, Text
from sqlalchemy.dialects.postgresql import JSONB

metadata = MetaData()

# The whole calibration file: JSONB on PostgreSQL (queryable), JSON text on SQLite.
Document = JSON().with_variant(JSONB(), "postgresql")

modules = Table(
    "modules", metadata,
    Column("serial", Text, primary_key=True),
    Column("first_seen_utc", Text, nullable=False),
)

calibrations = Table(
    "calibrations", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("serial", Text, ForeignKey("modules.serial"), nullable=False),
    Column("date_utc", Text, nullable=False),
    Column("method", Text, nullable=False),
    Column("operator", Text, nullable=False),
    Column("stand", Text, nullable=False),
    Column("software_version", Text, nullable=False),
    Column("duration_s", Float, nullable=False),
    Column("samples", Integer, nullable=False),
    Column("run_file", Text),
    Column("document", Document, nullable=False),
    Column("report_file", Text),
    Column("station", Text),
    Column("run_sha256", Text),
    Column("content_sha256", Text),
    Index("calibrations_by_module", "serial", "date_utc"),
    Index("calibrations_by_content", "content_sha256", unique=True),
    sqlite_autoincrement=True,
)

parameters = Table(
    "parameters", metadata,
    Column("calibration_id", Integer, ForeignKey("calibrations.id", ondelete="CASCADE"), primary_key=True),
    Column("name", Text, primary_key=True),
    Column("value", Float),
    Column("sigma", Float),
    Column("unit", Text, nullable=False),
    Column("position", Integer),  # the result's order: K, W0, angles, ...
)

# Which station each PostgreSQL login role stores as (filled by the owner; row-level security
# reads it, migration 0004). Unused by SQLite.
station_roles = Table(
    "station_roles", metadata,
    Column("role_name", Text, primary_key=True),
    Column("station", Text, nullable=False),
)

TABLES = ("modules", "calibrations", "parameters", "station_roles")
