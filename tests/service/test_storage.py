"""The storage contract on a real SQLite file and a real PostgreSQL server."""

import sqlite3
import threading
from datetime import UTC, datetime
from pathlib import Path

import pytest

from service.storage import EpochRecord, RunRecord, SqlStorage, TransitionRecord
from tests.ops.postgres import postgres_server, postgres_url  # noqa: F401 (fixtures)


def make_run(run_id: str = "r1") -> RunRecord:
    now = datetime.now(UTC)
    return RunRecord(
        id=run_id,
        name=None,
        status="created",
        status_reason="created",
        spec={"a": 1},
        curriculum={"tasks": []},
        policy_state={"task_id": 0},
        metrics_state={},
        next_epoch=0,
        current_task=0,
        last_trained_task=None,
        created_at=now,
        updated_at=now,
    )


def created(run: RunRecord) -> TransitionRecord:
    return TransitionRecord(run.id, "status", 0, "", "created", "created", run.created_at)


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """Every contract test runs on both backends."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'state.db'}"
    return request.getfixturevalue("postgres_url")


@pytest.fixture
def storage(database_url: str) -> SqlStorage:
    store = SqlStorage(database_url)
    yield store
    store.close()


def test_sqlite_runs_in_wal_mode(tmp_path: Path) -> None:
    storage = SqlStorage(f"sqlite:///{tmp_path / 'state.db'}")
    storage.create_run(make_run(), created(make_run()))
    storage.close()
    with sqlite3.connect(tmp_path / "state.db") as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_in_memory_database_is_refused() -> None:
    with pytest.raises(ValueError, match="in-memory"):
        SqlStorage("sqlite:///:memory:")


def test_reads_are_copies(storage: SqlStorage) -> None:
    storage.create_run(make_run(), created(make_run()))
    first = storage.get_run("r1")
    first.spec["a"] = 99
    first.status = "running"
    assert storage.get_run("r1").spec == {"a": 1}
    assert storage.get_run("r1").status == "created"
    assert storage.get_run("r1").created_at.tzinfo is not None


def test_transaction_commits_all_or_nothing(storage: SqlStorage) -> None:
    storage.create_run(make_run(), created(make_run()))
    now = datetime.now(UTC)
    record = EpochRecord("r1", 0, 0, {}, {}, {}, {}, now)
    with pytest.raises(RuntimeError), storage.transaction("r1") as tx:
        tx.add_epoch(record)
        tx.run.next_epoch = 1
        tx.save_run()
        raise RuntimeError("boom")
    assert list(storage.epochs("r1")) == []
    assert storage.get_run("r1").next_epoch == 0
    with storage.transaction("r1") as tx:
        tx.add_epoch(record)
        tx.run.next_epoch = 1
        tx.save_run()
    assert [e.epoch for e in storage.epochs("r1")] == [0]
    assert storage.get_run("r1").next_epoch == 1


def test_transaction_on_missing_run_yields_none(storage: SqlStorage) -> None:
    with storage.transaction("nope") as tx:
        assert tx is None


def test_concurrent_writers_lose_no_update(database_url: str) -> None:
    """Two storages (as two processes would) and many threads increment one counter."""
    stores = [SqlStorage(database_url), SqlStorage(database_url)]
    stores[0].create_run(make_run(), created(make_run()))

    def bump(store: SqlStorage) -> None:
        for _ in range(50):
            with store.transaction("r1") as tx:
                tx.run.next_epoch += 1
                tx.save_run()

    threads = [threading.Thread(target=bump, args=(stores[i % 2],)) for i in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert stores[1].get_run("r1").next_epoch == 300
    for store in stores:
        store.close()


def test_delete_removes_history(storage: SqlStorage) -> None:
    storage.create_run(make_run(), created(make_run()))
    with storage.transaction("r1") as tx:
        tx.add_epoch(EpochRecord("r1", 0, 0, {}, {}, {}, {}, datetime.now(UTC)))
    with storage.transaction("r1") as tx:
        tx.delete_run()
    assert storage.get_run("r1") is None
    assert list(storage.epochs("r1")) == [] and storage.transitions("r1") == []


def test_other_schema_revision_is_refused(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'old.db'}"
    SqlStorage(url).close()
    with sqlite3.connect(tmp_path / "old.db") as conn:
        conn.execute("UPDATE safestep_meta SET value = '999' WHERE key = 'revision'")
    with pytest.raises(RuntimeError, match="revision 999"):
        SqlStorage(url)
