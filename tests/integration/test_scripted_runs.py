"""A scripted trainer drives whole runs through a real teacher, over REST and over Zenoh."""

import signal
import threading
import time
from pathlib import Path

import httpx
import pytest

from tests.conftest import TeacherProcess
from trainer_client.connect import connect_teacher
from trainer_client.loop import train_run
from trainer_client.rest import RestTeacher
from trainer_client.retry import RetryPolicy
from trainer_client.scripted import ScriptedLearner
from trainer_client.zenoh_client import ZenohTeacher

RUN = {
    "curriculum": "main",
    "policy": {"kind": "adaptive", "beta": 1.0, "kappa": 3},
    "epoch_budget": 120,
    "eval_every": 10,
    "eval_episodes": 2,
    "seed": 3,
}


def new_run(url: str) -> str:
    run_id = httpx.post(url + "/runs", json=RUN).json()["id"]
    httpx.post(f"{url}/runs/{run_id}/start").raise_for_status()
    return run_id


def history(url: str, run_id: str) -> tuple[list[dict], list[dict]]:
    """Points and evaluations without what differs between runs (time, id)."""
    data = httpx.get(f"{url}/runs/{run_id}/progression").json()
    points = [{k: v for k, v in p.items() if k != "recorded_at"} for p in data["points"]]
    evaluations = [{k: v for k, v in e.items() if k != "recorded_at"} for e in data["evaluations"]]
    return points, evaluations


def drive(transport: str, teacher: TeacherProcess, run_id: str) -> None:
    address = teacher.url if transport == "rest" else teacher.zenoh
    client = connect_teacher(transport, address)
    try:
        last = train_run(client, run_id, ScriptedLearner(seed=3))
    finally:
        client.close()
    assert last.stop and last.status == "finished"


def test_rest_and_zenoh_give_identical_progressions(shared_teacher: TeacherProcess) -> None:
    runs = {}
    for transport in ("rest", "zenoh"):
        runs[transport] = new_run(shared_teacher.url)
        drive(transport, shared_teacher, runs[transport])
    rest, zenoh = (history(shared_teacher.url, runs[t]) for t in ("rest", "zenoh"))
    assert rest == zenoh
    points, evaluations = rest
    assert [p["epoch"] for p in points] == list(range(120))
    tasks = [p["task_id"] for p in points]
    assert sorted(set(tasks)) == list(range(7)), "the run went through all seven tasks"
    assert tasks == sorted(tasks), "adaptive never steps back"
    assert [e["epoch"] for e in evaluations] == list(range(9, 120, 10))


@pytest.mark.parametrize("transport", ["rest", "zenoh"])
def test_teacher_killed_mid_run_continues_exactly(
    transport: str, tmp_path: Path, shared_teacher: TeacherProcess
) -> None:
    reference = new_run(shared_teacher.url)
    drive("rest", shared_teacher, reference)

    teacher = TeacherProcess(tmp_path / "crash.db").start()
    run_id = new_run(teacher.url)
    retry = RetryPolicy(attempts=100, first_delay=0.05, max_delay=0.5)
    client = (
        RestTeacher(teacher.url, retry=retry)
        if transport == "rest"
        else ZenohTeacher(teacher.zenoh, retry=retry, timeout=2)
    )
    outcome: dict = {}

    def trainer() -> None:
        try:
            outcome["last"] = train_run(client, run_id, ScriptedLearner(seed=3, epoch_seconds=0.02))
        except Exception as exc:  # surfaced by the assertion below
            outcome["error"] = exc

    thread = threading.Thread(target=trainer)
    thread.start()
    kills = 0
    for at_epoch in (20, 50, 80):
        while httpx.get(f"{teacher.url}/runs/{run_id}").json()["next_epoch"] < at_epoch:
            time.sleep(0.01)
        teacher.stop(signal.SIGKILL)
        kills += 1
        time.sleep(0.3)
        teacher.start()
    thread.join(timeout=120)
    client.close()
    try:
        assert "error" not in outcome, outcome
        assert outcome["last"].status == "finished"
        assert history(teacher.url, run_id) == history(shared_teacher.url, reference)
    finally:
        teacher.stop()
    assert kills == 3
