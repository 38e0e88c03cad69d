"""kill -9 a real trainer (`safestep train`, OmniSafe PPOLag) in the middle of an epoch.

The teacher must hold exactly what it held before the kill (the half-trained epoch was
never reported), the trainer's checkpoint must hold the last reported epoch, and the
restarted trainer must resume from that checkpoint: it trains the interrupted epoch again,
not epoch 0, and the run ends with every epoch recorded once and the competence state
recorded before the kill untouched.
"""

import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from service.experiments.plan import worker_command
from tests.conftest import ROOT, TeacherProcess

pytestmark = pytest.mark.slow

SPEC = {
    "curriculum": "main",
    "policy": {"kind": "adaptive", "beta": 1.0, "kappa": 1},
    "epoch_budget": 3,
    "eval_every": 0,
    "labels": {"algo": "PPOLag"},
}


def teacher_state(url: str, run_id: str) -> tuple[dict, list[dict]]:
    run = httpx.get(f"{url}/runs/{run_id}").json()
    keep = ("next_epoch", "current_task", "ma_return", "ma_cost", "regret", "episodes")
    points = httpx.get(f"{url}/runs/{run_id}/progression").json()["points"]
    return {k: run[k] for k in keep}, points


def test_trainer_killed_mid_epoch_resumes_from_its_checkpoint(
    shared_teacher: TeacherProcess, tmp_path: Path
) -> None:
    url = shared_teacher.url
    run_id = httpx.post(url + "/runs", json=SPEC).json()["id"]
    httpx.post(f"{url}/runs/{run_id}/start").raise_for_status()
    command = worker_command(
        run_id, shared_teacher.zenoh, str(tmp_path), (sys.executable, "-m", "service.cli")
    )
    log = (tmp_path / "first.log").open("wb")
    first = subprocess.Popen(command, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 240
        while httpx.get(f"{url}/runs/{run_id}").json()["next_epoch"] < 1:
            assert first.poll() is None, (tmp_path / "first.log").read_text()[-3000:]
            assert time.monotonic() < deadline, "epoch 0 was never reported"
            time.sleep(0.1)
        time.sleep(0.3)  # into epoch 1 (1000 env steps and an update take about a second)
        before = teacher_state(url, run_id)
        assert first.poll() is None, "the trainer finished before the kill"
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=30)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
        log.close()
    assert first.returncode == -signal.SIGKILL
    after_kill = teacher_state(url, run_id)
    assert after_kill == before, "a killed epoch changed the teacher"
    assert after_kill[0]["next_epoch"] == 1
    assert (tmp_path / run_id / "checkpoint").is_dir()

    second = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stdout[-2000:] + second.stderr[-3000:]
    assert "fresh weights" not in second.stdout + second.stderr, "did not load the checkpoint"
    state, points = teacher_state(url, run_id)
    assert [p["epoch"] for p in points] == [0, 1, 2], "lost or doubled"
    assert points[0] == before[1][0], "the epoch recorded before the kill changed"
    assert points[1]["task_id"] == before[0]["current_task"], "resumed on another task"
    assert state["episodes"] == sum(p["episodes"] for p in points)
    run = httpx.get(f"{url}/runs/{run_id}").json()
    assert run["status"] == "finished"
    print(
        f"\n[fault] trainer kill -9 mid-epoch 1: teacher unchanged (next_epoch 1, "
        f"task {before[0]['current_task']}), resumed from checkpoint, epochs 0-2 once each"
    )
