"""The fleet's tables (SQLAlchemy 2 declarative models).

- ``tokens``: API tokens, stored as the sha256 of the token (never the token).
- ``customers``: one row per vehicle with its running totals and its summed
  histograms in :mod:`fleet.cells` format, updated in the same transaction
  as every log insert, so a ranking reads one row per customer.
- ``logs``: one row per classified log: the searchable fields plus the whole
  document, zlib- or gzip-compressed JSON (the per-second sequence lives there, not one
  row per second); ``body_sha256`` is the sha256 of the document as posted.
- ``damage_matrices``: every version of every matrix series. A series is a load
  and a statistic (median, min, max): versions count up within a series, so
  importing a load's min matrix never replaces its median one.
- ``change_counter``: one row whose ``seq`` every aggregate update increments
  as its last statement before commit and copies into ``customers.change_seq``.
  The row lock is held until commit, so sequence numbers are handed out in
  commit order: a reader that has seen ``change_seq`` s committed has seen
  every smaller one, and a ranking cache can fetch exactly the customers
  changed since it last looked (``change_seq > s``).

Changing a table means a new migration in ``fleet/migrations/versions``; a
test checks that the migrations and these models agree.

Imports SQLAlchemy only.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    BigInteger,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

__all__ = ["Base", "ChangeCounterRow", "CustomerRow", "DamageMatrixRow", "LogRow", "TokenRow"]

ID_LENGTH = 200
"""Longest log_id / vehicle_id (the classified-log validator allows 200 characters)."""


class Base(DeclarativeBase):
    """Declarative base of the fleet's tables."""


class TokenRow(Base):
    __tablename__ = "tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    token_sha256: Mapped[str] = mapped_column(String(64), unique=True)
    scope: Mapped[str] = mapped_column(String(16))
    vehicle_id: Mapped[str | None] = mapped_column(String(ID_LENGTH), nullable=True)
    label: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    revoked_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)


class CustomerRow(Base):
    __tablename__ = "customers"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    vehicle_id: Mapped[str] = mapped_column(String(ID_LENGTH), unique=True)
    logs: Mapped[int] = mapped_column(Integer, default=0)
    records: Mapped[int] = mapped_column(BigInteger, default=0)
    duration_s: Mapped[float] = mapped_column(Float, default=0.0)
    distance_m: Mapped[float] = mapped_column(Float, default=0.0)
    first_start_time: Mapped[datetime | None] = mapped_column(DateTime(timezone=True),
                                                               nullable=True)
    last_start_time: Mapped[datetime | None] = mapped_column(DateTime(timezone=True),
                                                              nullable=True)
    cells: Mapped[bytes] = mapped_column(LargeBinary, default=b"")
    vertical_above_top_speed_s: Mapped[int] = mapped_column(BigInteger, default=0)
    lateral_above_top_speed_s: Mapped[int] = mapped_column(BigInteger, default=0)
    longitudinal_above_top_speed_s: Mapped[int] = mapped_column(BigInteger, default=0)
    updated_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    change_seq: Mapped[int] = mapped_column(BigInteger, default=0, index=True)


class ChangeCounterRow(Base):
    """One row: the last change sequence number handed out (see :mod:`fleet.db.models`)."""

    __tablename__ = "change_counter"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    seq: Mapped[int] = mapped_column(BigInteger)


class LogRow(Base):
    __tablename__ = "logs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    log_id: Mapped[str] = mapped_column(String(ID_LENGTH), unique=True)
    customer_id: Mapped[int] = mapped_column(ForeignKey("customers.id"), index=True)
    start_time: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    duration_s: Mapped[float] = mapped_column(Float)
    distance_m: Mapped[float] = mapped_column(Float)
    records: Mapped[int] = mapped_column(Integer)
    curves: Mapped[int] = mapped_column(Integer)
    body_sha256: Mapped[str] = mapped_column(String(64))
    document: Mapped[bytes] = mapped_column(LargeBinary)
    received_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class DamageMatrixRow(Base):
    __tablename__ = "damage_matrices"
    __table_args__ = (UniqueConstraint("load", "statistic", "version",
                                       name="uq_damage_matrices_series_version"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    load: Mapped[str] = mapped_column(String(64), index=True)
    statistic: Mapped[str] = mapped_column(String(8))
    version: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(16))
    document: Mapped[str] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
