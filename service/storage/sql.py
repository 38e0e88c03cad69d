"""SQL storage for SQLite (default, WAL) and PostgreSQL, chosen by one database URL.

The schema is created on first open; `SCHEMA_REVISION` is stored in `safestep_meta`, and
a database from another revision is refused rather than silently misread.
"""

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import (
    JSON,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    create_engine,
    delete,
    event,
    insert,
    select,
    text,
    update,
)
from sqlalchemy.engine import Connection, Engine, make_url

from service.storage.base import (
    EpochRecord,
    EvaluationRecord,
    RunRecord,
    RunTransaction,
    Storage,
    TransitionRecord,
)

SCHEMA_REVISION = 1

metadata = MetaData()

runs = Table(
    "runs",
    metadata,
    Column("id", String(64), primary_key=True),
    Column("name", String(200)),
    Column("status", String(16), nullable=False, index=True),
    Column("status_reason", Text, nullable=False),
    Column("spec", JSON, nullable=False),
    Column("curriculum", JSON, nullable=False),
    Column("policy_state", JSON, nullable=False),
    Column("metrics_state", JSON, nullable=False),
    Column("next_epoch", Integer, nullable=False),
    Column("current_task", Integer, nullable=False),
    Column("last_trained_task", Integer),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("updated_at", DateTime(timezone=True), nullable=False),
    Column("last_report_at", DateTime(timezone=True)),
)

_run_fk = ForeignKey("runs.id", ondelete="CASCADE")

epochs = Table(
    "epochs",
    metadata,
    Column("run_id", String(64), _run_fk, primary_key=True),
    Column("epoch", Integer, primary_key=True),
    Column("task_id", Integer, nullable=False),
    Column("summary", JSON, nullable=False),
    Column("metrics", JSON, nullable=False),
    Column("policy_state", JSON, nullable=False),
    Column("assignment", JSON, nullable=False),
    Column("recorded_at", DateTime(timezone=True), nullable=False),
)

evaluations = Table(
    "evaluations",
    metadata,
    Column("run_id", String(64), ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True),
    Column("epoch", Integer, primary_key=True),
    Column("task_id", Integer, nullable=False),
    Column("summary", JSON, nullable=False),
    Column("mean_return", Float, nullable=False),
    Column("mean_cost", Float, nullable=False),
    Column("recorded_at", DateTime(timezone=True), nullable=False),
)

transitions = Table(
    "transitions",
    metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("run_id", String(64), ForeignKey("runs.id", ondelete="CASCADE"), nullable=False),
    Column("kind", String(16), nullable=False),
    Column("epoch", Integer, nullable=False),
    Column("before", Text, nullable=False),
    Column("after", Text, nullable=False),
    Column("reason", Text, nullable=False),
    Column("at", DateTime(timezone=True), nullable=False),
    Index("ix_transitions_run", "run_id", "id"),
)

meta = Table(
    "safestep_meta",
    metadata,
    Column("key", String(64), primary_key=True),
    Column("value", String(200), nullable=False),
)


def _utc(value: datetime | None) -> datetime | None:
    """SQLite drops the zone; every stored time is UTC."""
    if value is not None and value.tzinfo is None:
        return value.replace(tzinfo=UTC)
    return value


def _run(row: Any) -> RunRecord:
    data = dict(row._mapping)
    for key in ("created_at", "updated_at", "last_report_at"):
        data[key] = _utc(data[key])
    return RunRecord(**data)


def _epoch(row: Any) -> EpochRecord:
    data = dict(row._mapping)
    data["recorded_at"] = _utc(data["recorded_at"])
    return EpochRecord(**data)


def _evaluation(row: Any) -> EvaluationRecord:
    data = dict(row._mapping)
    data["recorded_at"] = _utc(data["recorded_at"])
    return EvaluationRecord(**data)


def _transition(row: Any) -> TransitionRecord:
    data = dict(row._mapping)
    data.pop("id")
    data["at"] = _utc(data["at"])
    return TransitionRecord(**data)


class _SqlRunTransaction(RunTransaction):
    def __init__(self, conn: Connection, run: RunRecord) -> None:
        self._conn = conn
        self.run = run
        self._deleted = False

    def epoch(self, epoch: int) -> EpochRecord | None:
        row = self._conn.execute(
            select(epochs).where(epochs.c.run_id == self.run.id, epochs.c.epoch == epoch)
        ).first()
        return _epoch(row) if row else None

    def evaluation(self, epoch: int) -> EvaluationRecord | None:
        query = select(evaluations).where(
            evaluations.c.run_id == self.run.id, evaluations.c.epoch == epoch
        )
        row = self._conn.execute(query).first()
        return _evaluation(row) if row else None

    def add_epoch(self, record: EpochRecord) -> None:
        self._conn.execute(insert(epochs).values(**asdict(record)))

    def add_evaluation(self, record: EvaluationRecord) -> None:
        self._conn.execute(insert(evaluations).values(**asdict(record)))

    def add_transition(self, record: TransitionRecord) -> None:
        self._conn.execute(insert(transitions).values(**asdict(record)))

    def save_run(self) -> None:
        values = asdict(self.run)
        run_id = values.pop("id")
        self._conn.execute(update(runs).where(runs.c.id == run_id).values(**values))

    def delete_run(self) -> None:
        for table in (epochs, evaluations, transitions):
            self._conn.execute(delete(table).where(table.c.run_id == self.run.id))
        self._conn.execute(delete(runs).where(runs.c.id == self.run.id))


class SqlStorage(Storage):
    """Storage on SQLAlchemy Core. `url` e.g. sqlite:///safestep.db or postgresql://..."""

    def __init__(self, url: str, sqlite_synchronous: str = "NORMAL") -> None:
        parsed = make_url(url)
        self.is_sqlite = parsed.get_backend_name() == "sqlite"
        if self.is_sqlite:
            if parsed.database in (None, "", ":memory:"):
                raise ValueError("SQLite storage needs a file (an in-memory db is not durable)")
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
            self.engine: Engine = create_engine(
                url, connect_args={"check_same_thread": False, "timeout": 30}
            )
            self._configure_sqlite(sqlite_synchronous)
        else:
            self.engine = create_engine(url, pool_pre_ping=True)
        # SQLite allows one writer: serialise this process's writers here instead of
        # letting them spin on the database lock.
        self._write_lock = threading.Lock() if self.is_sqlite else None
        self._create_schema()

    def _configure_sqlite(self, synchronous: str) -> None:
        if synchronous.upper() not in {"OFF", "NORMAL", "FULL", "EXTRA"}:
            raise ValueError(f"bad sqlite synchronous mode {synchronous!r}")

        @event.listens_for(self.engine, "connect")
        def _on_connect(dbapi_conn: Any, _record: Any) -> None:
            dbapi_conn.isolation_level = None  # we emit BEGIN ourselves
            cursor = dbapi_conn.cursor()
            cursor.execute("PRAGMA journal_mode=WAL")
            cursor.execute(f"PRAGMA synchronous={synchronous.upper()}")
            cursor.execute("PRAGMA foreign_keys=ON")
            cursor.execute("PRAGMA busy_timeout=30000")
            cursor.close()

        @event.listens_for(self.engine, "begin")
        def _on_begin(conn: Connection) -> None:
            immediate = conn.get_execution_options().get("safestep_write", False)
            conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")

    def _create_schema(self) -> None:
        with self._writing() as conn:
            metadata.create_all(conn)
            stored = conn.execute(select(meta.c.value).where(meta.c.key == "revision")).scalar()
            if stored is None:
                conn.execute(insert(meta).values(key="revision", value=str(SCHEMA_REVISION)))
            elif int(stored) != SCHEMA_REVISION:
                raise RuntimeError(
                    f"database schema revision {stored}, this safestep needs {SCHEMA_REVISION}"
                )

    @contextmanager
    def _writing(self) -> Iterator[Connection]:
        lock = self._write_lock
        if lock is not None:
            lock.acquire()
        try:
            with self.engine.connect() as conn:
                conn = conn.execution_options(safestep_write=True)
                with conn.begin():
                    yield conn
        finally:
            if lock is not None:
                lock.release()

    @contextmanager
    def _reading(self) -> Iterator[Connection]:
        with self.engine.connect() as conn, conn.begin():
            yield conn

    def create_run(self, run: RunRecord, transition: TransitionRecord) -> None:
        with self._writing() as conn:
            conn.execute(insert(runs).values(**asdict(run)))
            conn.execute(insert(transitions).values(**asdict(transition)))

    def get_run(self, run_id: str) -> RunRecord | None:
        with self._reading() as conn:
            row = conn.execute(select(runs).where(runs.c.id == run_id)).first()
        return _run(row) if row else None

    def list_runs(self, status: str | None = None) -> list[RunRecord]:
        query = select(runs).order_by(runs.c.created_at, runs.c.id)
        if status is not None:
            query = query.where(runs.c.status == status)
        with self._reading() as conn:
            return [_run(row) for row in conn.execute(query)]

    @contextmanager
    def transaction(self, run_id: str) -> Iterator[RunTransaction | None]:
        with self._writing() as conn:
            row = conn.execute(select(runs).where(runs.c.id == run_id).with_for_update()).first()
            yield _SqlRunTransaction(conn, _run(row)) if row else None

    def epochs(self, run_id: str) -> Iterator[EpochRecord]:
        query = select(epochs).where(epochs.c.run_id == run_id).order_by(epochs.c.epoch)
        with self._reading() as conn:
            rows = conn.execute(query).all()
        return (_epoch(row) for row in rows)

    def evaluations(self, run_id: str) -> list[EvaluationRecord]:
        query = (
            select(evaluations).where(evaluations.c.run_id == run_id).order_by(evaluations.c.epoch)
        )
        with self._reading() as conn:
            return [_evaluation(row) for row in conn.execute(query)]

    def transitions(self, run_id: str) -> list[TransitionRecord]:
        query = select(transitions).where(transitions.c.run_id == run_id).order_by(transitions.c.id)
        with self._reading() as conn:
            return [_transition(row) for row in conn.execute(query)]

    def ping(self) -> None:
        with self._reading() as conn:
            conn.execute(text("SELECT 1"))

    def close(self) -> None:
        self.engine.dispose()
