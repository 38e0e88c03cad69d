"""SQL storage for SQLite (default, WAL) and PostgreSQL, chosen by one database URL.

The schema is created on first open; `SCHEMA_REVISION` is stored in `safestep_meta`, and
a database from another revision is refused rather than silently misread.
"""

import json
import threading
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import fields
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TypeVar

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
    bindparam,
    create_engine,
    delete,
    event,
    insert,
    select,
    text,
    update,
)
from sqlalchemy.engine import Connection, Dialect, Engine, make_url

from service.storage._compiled import CompiledStatement
from service.storage.base import (
    EpochRecord,
    EvaluationRecord,
    RunRecord,
    RunTransaction,
    Storage,
    TransitionRecord,
)

R = TypeVar("R")

SCHEMA_REVISION = 2  # 2: worker leases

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
    Column("holder", String(200)),
    Column("lease_expires_at", DateTime(timezone=True)),
    Column("heartbeat_at", DateTime(timezone=True)),
    Column("checkpoint_uri", Text),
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


def _mapping(row: Any) -> dict[str, Any]:
    """A SQLAlchemy row, or the dict a compiled statement returns, as a fresh dict."""
    return row if isinstance(row, dict) else dict(row._mapping)


_TIMES = (
    "created_at",
    "updated_at",
    "last_report_at",
    "lease_expires_at",
    "heartbeat_at",
    "recorded_at",
    "at",
)


def _record(cls: type[R], row: Any) -> R:
    """A record from a row: its fields only (no surrogate keys), every time back in UTC."""
    data = _mapping(row)
    names = {field.name for field in fields(cls)}  # type: ignore[arg-type]
    return cls(**{k: _utc(v) if k in _TIMES else v for k, v in data.items() if k in names})


def _values(record: object) -> dict[str, Any]:
    """A record's fields, shallow (dataclasses.asdict deep-copies every nested dict)."""
    return {f.name: getattr(record, f.name) for f in fields(record)}  # type: ignore[arg-type]


# Columns a run transaction may change; the curriculum and creation time never change.
_RUN_STATE_COLUMNS = (
    "name",
    "status",
    "status_reason",
    "policy_state",
    "metrics_state",
    "next_epoch",
    "current_task",
    "last_trained_task",
    "updated_at",
    "last_report_at",
    "holder",
    "lease_expires_at",
    "heartbeat_at",
    "checkpoint_uri",
)
_by_run = runs.c.id == bindparam("run_id")


class _Statements:
    """The statements of a run transaction, compiled once for the engine's dialect."""

    def __init__(self, dialect: Dialect) -> None:
        def compiled(statement: Any, table: Table, keys: Any = None) -> CompiledStatement:
            return CompiledStatement(statement, table, dialect, keys)

        run_columns = [column for column in runs.c if column.name != "curriculum"]
        self.lock_run = compiled(select(*run_columns).where(_by_run).with_for_update(), runs)
        self.run_curriculum = compiled(select(runs.c.curriculum).where(_by_run), runs)
        state = {name: bindparam(name) for name in _RUN_STATE_COLUMNS}
        self.save_state = compiled(update(runs).where(_by_run).values(state), runs)
        self.save_spec = compiled(update(runs).where(_by_run).values(spec=bindparam("spec")), runs)
        self.epoch = compiled(
            select(epochs).where(
                epochs.c.run_id == bindparam("run_id"), epochs.c.epoch == bindparam("epoch")
            ),
            epochs,
        )
        self.evaluation = compiled(
            select(evaluations).where(
                evaluations.c.run_id == bindparam("run_id"),
                evaluations.c.epoch == bindparam("epoch"),
            ),
            evaluations,
        )
        self.insert = {
            table.name: compiled(table.insert(), table, keys)
            for table, keys in (
                (epochs, [f.name for f in fields(EpochRecord)]),
                (evaluations, [f.name for f in fields(EvaluationRecord)]),
                (transitions, [f.name for f in fields(TransitionRecord)]),
            )
        }
        self.delete = [
            compiled(delete(table).where(table.c.run_id == bindparam("run_id")), table)
            for table in (epochs, evaluations, transitions)
        ] + [compiled(delete(runs).where(_by_run), runs)]


class _SqlRunTransaction(RunTransaction):
    def __init__(self, cursor: Any, statements: _Statements, run: RunRecord) -> None:
        self._cursor = cursor
        self._sql = statements
        self.run = run
        self._loaded_spec = json.dumps(run.spec, sort_keys=True)

    def epoch(self, epoch: int) -> EpochRecord | None:
        row = self._sql.epoch.fetch_one(self._cursor, {"run_id": self.run.id, "epoch": epoch})
        return _record(EpochRecord, row) if row else None

    def evaluation(self, epoch: int) -> EvaluationRecord | None:
        values = {"run_id": self.run.id, "epoch": epoch}
        row = self._sql.evaluation.fetch_one(self._cursor, values)
        return _record(EvaluationRecord, row) if row else None

    def add_epoch(self, record: EpochRecord) -> None:
        self._sql.insert["epochs"].execute(self._cursor, _values(record))

    def add_evaluation(self, record: EvaluationRecord) -> None:
        self._sql.insert["evaluations"].execute(self._cursor, _values(record))

    def add_transition(self, record: TransitionRecord) -> None:
        self._sql.insert["transitions"].execute(self._cursor, _values(record))

    def save_run(self) -> None:
        run = self.run
        state = {name: getattr(run, name) for name in _RUN_STATE_COLUMNS}
        self._sql.save_state.execute(self._cursor, {"run_id": run.id, **state})
        if json.dumps(run.spec, sort_keys=True) != self._loaded_spec:
            self._sql.save_spec.execute(self._cursor, {"run_id": run.id, "spec": run.spec})

    def delete_run(self) -> None:
        for statement in self._sql.delete:
            statement.execute(self._cursor, {"run_id": self.run.id})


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
        self._write_lock: AbstractContextManager[Any] = (
            threading.Lock() if self.is_sqlite else nullcontext()
        )
        self._curricula: dict[str, dict[str, Any]] = {}
        self._sql = _Statements(self.engine.dialect)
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
        with self._write_lock, self.engine.connect() as conn:
            conn = conn.execution_options(safestep_write=True)
            with conn.begin():
                yield conn

    @contextmanager
    def _reading(self) -> Iterator[Connection]:
        with self.engine.connect() as conn, conn.begin():
            yield conn

    def create_run(self, run: RunRecord, transition: TransitionRecord) -> None:
        with self._writing() as conn:
            conn.execute(runs.insert(), _values(run))
            conn.execute(transitions.insert(), _values(transition))

    def get_run(self, run_id: str) -> RunRecord | None:
        with self._reading() as conn:
            row = conn.execute(select(runs).where(runs.c.id == run_id)).first()
        return _record(RunRecord, row) if row else None

    def list_runs(self, status: str | None = None) -> list[RunRecord]:
        query = select(runs).order_by(runs.c.created_at, runs.c.id)
        if status is not None:
            query = query.where(runs.c.status == status)
        with self._reading() as conn:
            return [_record(RunRecord, row) for row in conn.execute(query)]

    @contextmanager
    def transaction(self, run_id: str) -> Iterator[RunTransaction | None]:
        """The run's row locked on a bare DBAPI connection (see `_compiled` for why)."""
        with self._write_lock:
            connection = self.engine.raw_connection()
            try:
                cursor = connection.cursor()
                if self.is_sqlite:
                    cursor.execute("BEGIN IMMEDIATE")
                try:
                    row = self._sql.lock_run.fetch_one(cursor, {"run_id": run_id})
                    if row is None:
                        yield None
                    else:
                        row["curriculum"] = self._curriculum(cursor, run_id)
                        yield _SqlRunTransaction(cursor, self._sql, _record(RunRecord, row))
                except BaseException:
                    connection.rollback()
                    raise
                connection.commit()
            finally:
                connection.close()

    def _curriculum(self, cursor: Any, run_id: str) -> dict[str, Any]:
        """A run's curriculum never changes: read (and parse) it once per process."""
        cached = self._curricula.get(run_id)
        if cached is None:
            row = self._sql.run_curriculum.fetch_one(cursor, {"run_id": run_id})
            assert row is not None
            cached = self._curricula[run_id] = row["curriculum"]
        return cached

    def epochs(self, run_id: str) -> Iterator[EpochRecord]:
        query = select(epochs).where(epochs.c.run_id == run_id).order_by(epochs.c.epoch)
        with self._reading() as conn:
            rows = conn.execute(query).all()
        return (_record(EpochRecord, row) for row in rows)

    def epoch_metrics(
        self, run_id: str, since_epoch: int = 0
    ) -> list[tuple[int, int, dict[str, Any]]]:
        query = (
            select(epochs.c.epoch, epochs.c.task_id, epochs.c.metrics)
            .where(epochs.c.run_id == run_id, epochs.c.epoch >= since_epoch)
            .order_by(epochs.c.epoch)
        )
        with self._reading() as conn:
            return [tuple(row) for row in conn.execute(query)]

    def evaluations(self, run_id: str) -> list[EvaluationRecord]:
        query = (
            select(evaluations).where(evaluations.c.run_id == run_id).order_by(evaluations.c.epoch)
        )
        with self._reading() as conn:
            return [_record(EvaluationRecord, row) for row in conn.execute(query)]

    def transitions(self, run_id: str) -> list[TransitionRecord]:
        query = select(transitions).where(transitions.c.run_id == run_id).order_by(transitions.c.id)
        with self._reading() as conn:
            return [_record(TransitionRecord, row) for row in conn.execute(query)]

    def ping(self) -> None:
        with self._reading() as conn:
            conn.execute(text("SELECT 1"))

    def close(self) -> None:
        self.engine.dispose()
