"""modules, calibrations and their parameters (schema version 1 of triadcal 0.2)"""
import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects.postgresql import JSONB

revision = "0001"
down_revision = None


def upgrade() -> None:
    op.create_table(
        "modules",
        sa.Column("serial", sa.Text, primary_key=True),
        sa.Column("first_seen_utc", sa.Text, nullable=False),
    )
    op.create_table(
        "calibrations",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("serial", sa.Text, sa.ForeignKey("modules.serial"), nullable=False),
        sa.Column("date_utc", sa.Text, nullable=False),
        sa.Column("method", sa.Text, nullable=False),
        sa.Column("operator", sa.Text, nullable=False),
        sa.Column("stand", sa.Text, nullable=False),
        sa.Column("software_version", sa.Text, nullable=False),
        sa.Column("duration_s", sa.Float, nullable=False),
        sa.Column("samples", sa.Integer, nullable=False),
        sa.Column("run_file", sa.Text),
        sa.Column("document", sa.JSON().with_variant(JSONB(), "postgresql"), nullable=False),
        sqlite_autoincrement=True,
    )
    op.create_table(
        "parameters",
        sa.Column("calibration_id", sa.Integer, sa.ForeignKey("calibrations.id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("name", sa.Text, primary_key=True),
        sa.Column("value", sa.Float),
        sa.Column("sigma", sa.Float),
        sa.Column("unit", sa.Text, nullable=False),
    )
