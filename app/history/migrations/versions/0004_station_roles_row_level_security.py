"""station_roles; on PostgreSQL, row-level security: a station role writes only its own station's records

The station of a row is checked against the database role that writes it (current_user,
mapped to a station by station_roles, which only the owner fills), never taken from what the
client sends. Parameter rows go only into records of the role's own station. The owner
(migrations, --copy-to) is not subject to the policies; every role may read every record.
"""
import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"

_ROLE_STATION = "(SELECT s.station FROM station_roles s WHERE s.role_name = current_user)"
# Each table's INSERT check; None: no policy lets anyone but the owner add a row.
INSERT_CHECKS = {
    "station_roles": None,
    "calibrations": f"station = {_ROLE_STATION}",
    "parameters": f"EXISTS (SELECT 1 FROM calibrations c WHERE c.id = calibration_id AND c.station = {_ROLE_STATION})",
}


def upgrade() -> None:
    op.create_table(
        "station_roles",
        sa.Column("role_name", sa.Text, primary_key=True),
        sa.Column("station", sa.Text, nullable=False),
    )
    if op.get_bind().dialect.name != "postgresql":
        return  # a SQLite file has no roles: who can write it is its file permissions
    for table, check in INSERT_CHECKS.items():
        op.execute(f"ALTER TABLE {table} ENABLE ROW LEVEL SECURITY")
        op.execute(f"CREATE POLICY {table}_read ON {table} FOR SELECT USING (true)")
        if check is not None:
            op.execute(f"CREATE POLICY {table}_own_station ON {table} FOR INSERT WITH CHECK ({check})")
