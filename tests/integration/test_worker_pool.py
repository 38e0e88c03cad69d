"""Worker pool: real teacher, real `safestep worker` processes claiming runs with leases."""

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.conftest import ROOT, TeacherProcess

LEASE = 2.0


@pytest.fixture
def teacher(tmp_path: Path) -> Iterator[TeacherProcess]:
    process = TeacherProcess(
        tmp_path / "pool.db", env={"SAFESTEP_LEASE_SECONDS": str(LEASE)}
    ).start()
    yield process
    process.stop()


class Worker:
    """`safestep worker` in its own process group (so kill -9 takes its slots too)."""

    def __init__(
        self, teacher: TeacherProcess, name: str, checkpoints: Path, scripted: float | None = 0.05
    ) -> None:
        command = [
            sys.executable,
            "-m",
            "service.cli",
            "worker",
            "--teacher",
            teacher.zenoh,
            "--name",
            name,
            "--checkpoints",
            str(checkpoints),
            "--idle-poll",
            "0.3",
        ]
        command += ["--scripted", str(scripted)] if scripted is not None else []
        self.log = (checkpoints.parent / f"{name}.log").open("wb")
        self.proc = subprocess.Popen(
            command, cwd=ROOT, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True
        )

    def kill(self, sig: int = signal.SIGKILL) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, sig)
            self.proc.wait(timeout=30)


@pytest.fixture
def workers(teacher: TeacherProcess, tmp_path: Path) -> Iterator[callable]:
    started: list[Worker] = []

    def start(name: str, scripted: float | None = 0.05) -> Worker:
        worker = Worker(teacher, name, tmp_path / "checkpoints", scripted)
        started.append(worker)
        return worker

    yield start
    for worker in started:
        worker.kill(signal.SIGTERM)


def new_run(teacher: TeacherProcess, budget: int, **spec: object) -> str:
    body = {
        "curriculum": "main",
        "policy": {"kind": "adaptive", "kappa": 3},
        "epoch_budget": budget,
        "eval_every": 0,
        **spec,
    }
    run_id = httpx.post(teacher.url + "/runs", json=body).json()["id"]
    httpx.post(f"{teacher.url}/runs/{run_id}/start").raise_for_status()
    return run_id


def run(teacher: TeacherProcess, run_id: str) -> dict:
    return httpx.get(f"{teacher.url}/runs/{run_id}").json()


def wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def holders(teacher: TeacherProcess, run_id: str) -> list[str]:
    transitions = httpx.get(f"{teacher.url}/runs/{run_id}/progression").json()["transitions"]
    return [t["after"] for t in transitions if t["kind"] == "lease" and t["after"]]


def test_two_workers_share_three_runs(teacher: TeacherProcess, workers) -> None:
    workers("a")
    workers("b")
    run_ids = [new_run(teacher, budget=30) for _ in range(3)]
    wait_for(
        lambda: all(run(teacher, r)["status"] == "finished" for r in run_ids),
        60,
        "three finished runs",
    )
    trained_by = {r: holders(teacher, r) for r in run_ids}
    assert all(len(names) == 1 for names in trained_by.values()), trained_by
    assert {names[0] for names in trained_by.values()} == {"a/0", "b/0"}
    for run_id in run_ids:
        points = httpx.get(f"{teacher.url}/runs/{run_id}/progression").json()["points"]
        assert [p["epoch"] for p in points] == list(range(30))
        assert run(teacher, run_id)["holder"] is None  # released at the end
    assert httpx.get(teacher.url + "/workers").json() == []


def test_killed_worker_is_taken_over_after_its_lease(teacher: TeacherProcess, workers) -> None:
    run_id = new_run(teacher, budget=80)
    a = workers("a")
    wait_for(lambda: run(teacher, run_id)["next_epoch"] >= 15, 60, "worker a training")
    assert run(teacher, run_id)["holder"] == "a/0"
    a.kill()  # kill -9, slot and supervisor
    killed_at = time.monotonic()
    frozen = run(teacher, run_id)["next_epoch"]
    workers("b")
    wait_for(lambda: run(teacher, run_id)["holder"] == "b/0", 30, "takeover by b")
    assert time.monotonic() - killed_at >= LEASE * 0.8, "taken over only after the lease"
    wait_for(lambda: run(teacher, run_id)["status"] == "finished", 60, "run finished on b")
    points = httpx.get(f"{teacher.url}/runs/{run_id}/progression").json()["points"]
    assert [p["epoch"] for p in points] == list(range(80)), "every epoch counted once"
    assert holders(teacher, run_id) == ["a/0", "b/0"]
    assert frozen >= 15

    late = {
        "run_id": run_id,
        "epoch": 80,
        "task_id": 0,
        "env_steps": 1000,
        "episodes": [],
        "worker": "a/0",
    }
    refused = httpx.post(f"{teacher.url}/runs/{run_id}/epochs", json=late)
    assert refused.status_code == 409  # finished; and for a live run:
    live = new_run(teacher, budget=1000)
    wait_for(lambda: run(teacher, live)["holder"] == "b/0", 30, "b claims the next run")
    late.update(run_id=live, epoch=run(teacher, live)["next_epoch"])
    refused = httpx.post(f"{teacher.url}/runs/{live}/epochs", json=late)
    assert refused.status_code == 409 and refused.json()["code"] == "lease_lost"


def test_stopped_run_stops_within_one_epoch(teacher: TeacherProcess, workers) -> None:
    workers("a", scripted=0.2)
    run_id = new_run(teacher, budget=1000)
    wait_for(lambda: run(teacher, run_id)["next_epoch"] >= 3, 30, "training")
    at_stop = httpx.post(f"{teacher.url}/runs/{run_id}/stop").json()["next_epoch"]
    time.sleep(1.5)  # ~7 epochs' time
    assert run(teacher, run_id)["next_epoch"] <= at_stop + 1
    assert run(teacher, run_id)["status"] == "stopped"
    # started again, it is claimed and continues where it stopped
    httpx.post(f"{teacher.url}/runs/{run_id}/start").raise_for_status()
    wait_for(lambda: run(teacher, run_id)["next_epoch"] > at_stop + 2, 30, "resumed")


@pytest.mark.slow
def test_worker_with_a_real_omnisafe_learner(teacher: TeacherProcess, workers) -> None:
    workers("real", scripted=None)
    run_id = new_run(teacher, budget=2, labels={"algo": "PPOLag"})
    wait_for(lambda: run(teacher, run_id)["status"] == "finished", 180, "two real epochs")
    points = httpx.get(f"{teacher.url}/runs/{run_id}/progression").json()["points"]
    assert [p["epoch"] for p in points] == [0, 1]
    assert all(p["episodes"] >= 1 and p["learning_rate"] for p in points)
