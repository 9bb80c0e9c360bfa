"""Alembic's entry point: run the migrations on the connection triadcal hands over.

The connection is already inside the transaction that holds the migration lock, so the
version is read and every revision applied under that one lock (docs/history.md).
"""
from alembic import context

context.configure(connection=context.config.attributes["connection"], transactional_ddl=True)
with context.begin_transaction():
    context.run_migrations()
