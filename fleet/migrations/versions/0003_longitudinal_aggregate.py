"""A customer's aggregate gains the longitudinal histogram (issue 20).

Classified logs now carry a longitudinal acceleration x speed histogram; a
customer's stored cells (:mod:`fleet.cells`) gain its 132 cells (240..371)
and cell 372, the riding seconds of logs without one, and the customer row
gains ``longitudinal_above_top_speed_s``. Every log stored before this
revision was written without the histogram (the service refused unknown
histograms), so the upgrade reads each customer's logs in row id order, the
order ingest added them, and puts their riding seconds and distance into
cell 372 with the arithmetic ingest uses now: the aggregate is bit for bit
what posting the same logs today gives, so an erasure, which recomputes
from the remaining logs, stays exact.

The downgrade drops the column and the cells from 240 on (the longitudinal
data of logs posted since is lost from the aggregate, the logs keep it).

Revision ID: 0003_longitudinal_aggregate
Revises: 0002_matrix_statistic
Create Date: 2026-12-18
"""

from __future__ import annotations

import json
import zlib

import numpy as np
import sqlalchemy as sa
from alembic import op

__all__ = ["downgrade", "upgrade"]

revision = "0003_longitudinal_aggregate"
down_revision = "0002_matrix_statistic"
branch_labels = None
depends_on = None

# The stored cell record of fleet.cells, fixed here: a migration must not change with the code.
_CELL = np.dtype([("cell", "<u2"), ("n", "<u4"), ("d", "<f8")])
_FIRST_LONGITUDINAL = 240
_UNMEASURED = 372
_MOVING_MPS = 2.5  # onboard.histograms.STANDSTILL_MPS

_CUSTOMERS = sa.table("customers", sa.column("id", sa.Integer()),
                      sa.column("cells", sa.LargeBinary()))
_LOGS = sa.table("logs", sa.column("id", sa.Integer()), sa.column("customer_id", sa.Integer()),
                 sa.column("document", sa.LargeBinary()))


def _unmeasured(document: bytes) -> tuple[int, float]:
    """Riding seconds and their distance (m) of a stored log without a longitudinal
    histogram, as onboard.classified_log.unmeasured_longitudinal counts them."""
    doc = json.loads(zlib.decompress(document, wbits=32 + zlib.MAX_WBITS))
    if "longitudinal" in doc["histograms"]:  # pragma: no cover - no such log before 0003
        return 0, 0.0
    v = np.array([np.nan if r["speed_mps"] is None else r["speed_mps"] for r in doc["seconds"]],
                 dtype=float)
    d = np.array([r["distance_m"] for r in doc["seconds"]], dtype=float)
    moving = np.isfinite(v) & (v >= _MOVING_MPS)
    return int(moving.sum()), float(d[moving].sum()) if d.size else 0.0


def upgrade() -> None:
    with op.batch_alter_table("customers") as batch:
        batch.add_column(sa.Column("longitudinal_above_top_speed_s", sa.BigInteger(),
                                   nullable=False, server_default="0"))
    conn = op.get_bind()
    ids = conn.execute(sa.select(_LOGS.c.customer_id).distinct()).scalars().all()
    for cid in ids:
        seconds, metres = 0, 0.0
        for (document,) in conn.execute(sa.select(_LOGS.c.document)
                                        .where(_LOGS.c.customer_id == cid)
                                        .order_by(_LOGS.c.id)):
            n, d = _unmeasured(document)
            seconds, metres = seconds + n, metres + d  # ingest's order and arithmetic
        if seconds == 0 and metres == 0.0:
            continue
        blob = conn.execute(sa.select(_CUSTOMERS.c.cells).where(_CUSTOMERS.c.id == cid)).scalar()
        rec = np.frombuffer(blob or b"", dtype=_CELL)
        rec = rec[rec["cell"] < _UNMEASURED]
        extra = np.array([(_UNMEASURED, seconds, metres)], dtype=_CELL)
        conn.execute(_CUSTOMERS.update().where(_CUSTOMERS.c.id == cid)
                     .values(cells=np.concatenate([rec, extra]).tobytes()))


def downgrade() -> None:
    conn = op.get_bind()
    for cid, blob in conn.execute(sa.select(_CUSTOMERS.c.id, _CUSTOMERS.c.cells)).all():
        rec = np.frombuffer(blob or b"", dtype=_CELL)
        if (rec["cell"] >= _FIRST_LONGITUDINAL).any():
            conn.execute(_CUSTOMERS.update().where(_CUSTOMERS.c.id == cid)
                         .values(cells=rec[rec["cell"] < _FIRST_LONGITUDINAL].tobytes()))
    # ALTER TABLE ... DROP COLUMN in place (SQLite >= 3.35, PostgreSQL): a batch copy of
    # the table would trip the logs' foreign key on SQLite
    op.execute("ALTER TABLE customers DROP COLUMN longitudinal_above_top_speed_s")
