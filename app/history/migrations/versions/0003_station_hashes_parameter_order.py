"""station, run hash and content hash per calibration (one row per calibration file); parameter order

Existing rows get their content hash; a calibration file stored more than once (triadcal
0.2 did not de-duplicate) keeps its first row. Parameters keep the order they were stored
in. The schema_version table of triadcal 0.2 gives way to Alembic's alembic_version.
"""
import json

import sqlalchemy as sa
from alembic import op

from triadcal.app.history.fingerprint import document_sha256

revision = "0003"
down_revision = "0002"


def upgrade() -> None:
    for name in ("station", "run_sha256", "content_sha256"):
        op.add_column("calibrations", sa.Column(name, sa.Text))
    op.add_column("parameters", sa.Column("position", sa.Integer))
    bind = op.get_bind()
    seen: set[str] = set()
    for calibration_id, document in bind.execute(sa.text("SELECT id, document FROM calibrations ORDER BY id")):
        digest = document_sha256(json.loads(document) if isinstance(document, str) else document)
        if digest in seen:
            bind.execute(sa.text("DELETE FROM parameters WHERE calibration_id = :id"), {"id": calibration_id})
            bind.execute(sa.text("DELETE FROM calibrations WHERE id = :id"), {"id": calibration_id})
            continue
        seen.add(digest)
        bind.execute(sa.text("UPDATE calibrations SET content_sha256 = :digest WHERE id = :id"),
                     {"digest": digest, "id": calibration_id})
    if bind.dialect.name == "sqlite":  # rowid is the order 0.2 stored them in (PostgreSQL had no rows)
        bind.execute(sa.text("UPDATE parameters SET position = rowid"))
    op.create_index("calibrations_by_content", "calibrations", ["content_sha256"], unique=True)
    op.execute("DROP TABLE IF EXISTS schema_version")
