"""kill -9 the teacher at 20 random points while two scripted trainers (REST and Zenoh) run.

Each kill lands at a random epoch and a random instant inside it (mid-training, mid-report,
mid-commit); the teacher restarts on the same database and the trainers retry. Both runs
must end with a progression identical to an uninterrupted run of the same script: every
summary recorded exactly once, none lost, none doubled. The same drill with PostgreSQL as
the store runs fewer kills (the store's durability, not the count, is what differs).
"""

import random
import signal
import threading
import time
from pathlib import Path

import httpx
import pytest

from tests.conftest import TeacherProcess
from tests.integration.test_scripted_runs import RUN, drive, history, new_run
from tests.ops.postgres import postgres_server, postgres_url  # noqa: F401 (fixtures)
from trainer_client.loop import train_run
from trainer_client.rest import RestTeacher
from trainer_client.retry import RetryPolicy
from trainer_client.scripted import ScriptedLearner
from trainer_client.zenoh_client import ZenohTeacher

RETRY = RetryPolicy(attempts=200, first_delay=0.05, max_delay=0.5)


def next_epoch(url: str, run_id: str) -> int:
    return httpx.get(f"{url}/runs/{run_id}", timeout=5).json()["next_epoch"]


@pytest.mark.parametrize(("backend", "kills"), [("sqlite", 20), ("postgresql", 3)])
def test_teacher_killed_at_random_points_loses_and_doubles_nothing(
    backend: str,
    kills: int,
    tmp_path: Path,
    shared_teacher: TeacherProcess,
    request: pytest.FixtureRequest,
) -> None:
    reference = new_run(shared_teacher.url)
    drive("rest", shared_teacher, reference)
    expected = history(shared_teacher.url, reference)

    env = {}
    if backend == "postgresql":
        env["SAFESTEP_DATABASE_URL"] = request.getfixturevalue("postgres_url")
    teacher = TeacherProcess(tmp_path / "crash.db", env=env).start()
    runs = {"rest": new_run(teacher.url), "zenoh": new_run(teacher.url)}
    clients = {
        "rest": RestTeacher(teacher.url, retry=RETRY, timeout=5),
        "zenoh": ZenohTeacher(teacher.zenoh, retry=RETRY, timeout=2),
    }
    outcome: dict[str, object] = {}

    def trainer(transport: str) -> None:
        learner = ScriptedLearner(seed=3, epoch_seconds=0.01)
        try:
            outcome[transport] = train_run(clients[transport], runs[transport], learner)
        except Exception as exc:  # surfaced by the assertions below
            outcome[transport] = exc

    rng = random.Random(f"kills/{backend}")
    budget = RUN["epoch_budget"]
    kill_epochs = sorted(rng.sample(range(3, budget - 3), kills))
    threads = [threading.Thread(target=trainer, args=(t,)) for t in runs]
    started = time.monotonic()
    for thread in threads:
        thread.start()
    done, down = 0, 0.0
    try:
        for at_epoch in kill_epochs:
            deadline = time.monotonic() + 60
            while min(next_epoch(teacher.url, r) for r in runs.values()) < at_epoch:
                assert time.monotonic() < deadline, f"no progress to epoch {at_epoch}"
                time.sleep(0.005)
            time.sleep(rng.uniform(0, 0.015))  # somewhere inside the next epoch's cycle
            teacher.stop(signal.SIGKILL)
            done += 1
            restart = time.monotonic()
            teacher.start()
            down += time.monotonic() - restart
        for thread in threads:
            thread.join(timeout=120)
        elapsed = time.monotonic() - started
        for transport, run_id in runs.items():
            last = outcome[transport]
            assert not isinstance(last, Exception), f"{transport}: {last!r}"
            assert last.status == "finished"
            points, evaluations = history(teacher.url, run_id)
            assert [p["epoch"] for p in points] == list(range(budget)), "lost or doubled"
            run = httpx.get(f"{teacher.url}/runs/{run_id}").json()
            assert run["episodes"] == budget * 3, "an epoch's episodes were counted twice"
            assert (points, evaluations) == expected, f"{transport} progression differs"
    finally:
        for client in clients.values():
            client.close()
        teacher.stop()
    assert done == kills
    print(
        f"\n[fault] {backend}: {done} kill -9 of the teacher, 2 runs x {budget} epochs "
        f"(REST + Zenoh): lost 0, doubled 0, progressions identical; {elapsed:.1f} s "
        f"({down:.1f} s restarting)"
    )
