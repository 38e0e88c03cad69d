"""PostgreSQL as the teacher's store: the same behaviour as SQLite, through the same code.

(The storage contract suite itself, tests/service/test_storage.py, runs on both backends.)
Here: racing duplicate reports through two cores on one database, as two teacher processes
would, serialise without a lost update or a double count; a real teacher daemon runs a
scripted run on PostgreSQL; and `/health` reports a store outage and its end.
"""

import shutil
import subprocess
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from schemas import EpochSummary, RunCreate
from service.app import build_teacher
from service.settings import Settings
from service.teacher import TeacherService
from tests.conftest import TeacherProcess
from tests.integration.test_scripted_runs import drive, history, new_run
from tests.ops.postgres import SCRIPT, postgres_server, postgres_url  # noqa: F401 (fixtures)
from trainer_client.scripted import ScriptedLearner


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'state.db'}"
    return request.getfixturevalue("postgres_url")


def test_racing_duplicate_reports_count_once(database_url: str) -> None:
    """Two cores x 4 threads each send every epoch of one run; each epoch lands once."""
    reference = build_teacher(Settings(database_url=database_url))
    cores = [build_teacher(Settings(database_url=database_url)) for _ in range(2)]
    spec = RunCreate(epoch_budget=40, eval_every=0, seed=5)
    serial_id, race_id = (reference.create_run(spec).id for _ in range(2))
    learner, summaries, task = ScriptedLearner(seed=5), [], 0
    for run_id in (serial_id, race_id):
        reference.start_run(run_id)
    for epoch in range(spec.epoch_budget):  # the script, reported serially once
        if learner.current_task != task:
            learner.switch_task(task, True, True)
        episodes, stats = learner.train_epoch(task)
        summary = EpochSummary(
            run_id=serial_id,
            epoch=epoch,
            task_id=task,
            env_steps=1000,
            episodes=episodes,
            learner=stats,
        )
        task = reference.record_epoch(summary).task_id
        summaries.append(summary.model_copy(update={"run_id": race_id}))
    errors: list[BaseException] = []
    barrier = threading.Barrier(8)

    def racer(core: TeacherService) -> None:
        barrier.wait()
        try:
            for summary in summaries:
                core.record_epoch(summary)
        except Exception as exc:  # surfaced by the assertion below
            errors.append(exc)

    threads = [threading.Thread(target=racer, args=(cores[i % 2],)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    try:
        assert errors == []
        raced, serial = reference.progression(race_id), reference.progression(serial_id)
        assert [p.epoch for p in raced.points] == list(range(spec.epoch_budget)), "lost/doubled"
        assert reference.get_run(race_id).episodes == spec.epoch_budget * 3, "double-counted"
        strip = {"recorded_at"}
        assert [p.model_dump(exclude=strip) for p in raced.points] == [
            p.model_dump(exclude=strip) for p in serial.points
        ]
    finally:
        for core in (*cores, reference):
            core.storage.close()


def test_teacher_daemon_on_postgresql_matches_sqlite(
    postgres_url: str,  # noqa: F811
    tmp_path: Path,
    shared_teacher: TeacherProcess,
) -> None:
    reference = new_run(shared_teacher.url)
    drive("rest", shared_teacher, reference)
    env = {"SAFESTEP_DATABASE_URL": postgres_url}
    with TeacherProcess(tmp_path / "unused.db", env=env) as teacher:
        run_id = new_run(teacher.url)
        drive("zenoh", teacher, run_id)
        assert history(teacher.url, run_id) == history(shared_teacher.url, reference)
    assert not (tmp_path / "unused.db").exists(), "the daemon wrote SQLite, not PostgreSQL"


@pytest.fixture
def own_postgres() -> Iterator[tuple[str, Path]]:
    """A PostgreSQL of this test's own, so that it can be stopped and started again."""
    directory = Path(tempfile.mkdtemp(prefix="safestep-pg-outage-")) / "cluster"
    result = subprocess.run(
        ["bash", str(SCRIPT), "start", str(directory)], capture_output=True, text=True, timeout=120
    )
    if result.returncode == 3:
        pytest.skip(f"PostgreSQL is not installed here ({result.stderr.strip()})")
    assert result.returncode == 0, result.stderr
    yield result.stdout.strip(), directory
    subprocess.run(["bash", str(SCRIPT), "stop", str(directory)], timeout=120, check=False)
    shutil.rmtree(directory.parent, ignore_errors=True)


def test_health_reports_a_store_outage(own_postgres: tuple[str, Path], tmp_path: Path) -> None:
    url, directory = own_postgres
    with TeacherProcess(tmp_path / "unused.db", env={"SAFESTEP_DATABASE_URL": url}) as teacher:
        healthy = {"ok": True, "storage": "ok", "zenoh": "ok"}
        assert httpx.get(teacher.url + "/health").json() == healthy
        subprocess.run(["bash", str(SCRIPT), "pause", str(directory)], check=True, timeout=60)
        down = httpx.get(teacher.url + "/health", timeout=30)
        assert down.status_code == 503
        assert down.json()["storage"].startswith("error") and down.json()["zenoh"] == "ok"
        subprocess.run(["bash", str(SCRIPT), "resume", str(directory)], check=True, timeout=60)
        up = httpx.get(teacher.url + "/health", timeout=30)
        assert up.status_code == 200, up.text
        assert up.json() == healthy
