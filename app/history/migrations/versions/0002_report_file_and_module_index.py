"""report file per calibration; index for a module's calibrations over time (schema version 2)"""
import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"


def upgrade() -> None:
    op.add_column("calibrations", sa.Column("report_file", sa.Text))
    op.create_index("calibrations_by_module", "calibrations", ["serial", "date_utc"])
