"""A real teacher and a real OmniSafe trainer: 1000-step epochs on Safety-Gymnasium tasks."""

import subprocess
import sys
from pathlib import Path

import httpx
import pytest
import torch

from service.experiments.plan import worker_command
from tests.conftest import ROOT, TeacherProcess
from trainer_client.connect import connect_teacher
from trainer_client.learner import CurriculumLearner, LearnerConfig
from trainer_client.loop import train_run

pytestmark = pytest.mark.slow

STATIC_SWITCH_AT_2 = {
    "curriculum": "main",
    "policy": {"kind": "static", "switch_epochs": [2]},
    "epoch_budget": 3,
    "eval_every": 0,
    "labels": {"algo": "PPOLag"},
}


class RecordingLearner(CurriculumLearner):
    """The real learner, noting its actor, lr and multiplier around each task switch."""

    switches: list[dict]

    def switch_task(self, task_id: int, reset_lr: bool, keep_multiplier: bool) -> None:
        before = self._snapshot() if self._algo is not None else None
        super().switch_task(task_id, reset_lr, keep_multiplier)
        self.switches = [
            *getattr(self, "switches", []),
            {
                "task": task_id,
                "before": before,
                "after": self._snapshot(),
                "flags": (reset_lr, keep_multiplier),
            },
        ]

    def _snapshot(self) -> dict:
        actor = self.algo._actor_critic.actor
        return {
            "actor": [p.detach().clone() for p in actor.parameters()],
            "lr": self.learning_rate,
            "multiplier": self.lagrange_multiplier,
        }


def new_run(url: str, **spec: object) -> str:
    run_id = httpx.post(url + "/runs", json={**STATIC_SWITCH_AT_2, **spec}).json()["id"]
    httpx.post(f"{url}/runs/{run_id}/start").raise_for_status()
    return run_id


@pytest.mark.parametrize(
    ("transport", "on_change"),
    [
        ("zenoh", {"reset_lr": True, "keep_multiplier": True}),
        ("rest", {"reset_lr": False, "keep_multiplier": False}),
    ],
)
def test_static_switch_at_epoch_two(
    transport: str, on_change: dict, shared_teacher: TeacherProcess, tmp_path: Path
) -> None:
    run_id = new_run(shared_teacher.url, on_task_change=on_change)
    address = shared_teacher.zenoh if transport == "zenoh" else shared_teacher.url
    with connect_teacher(transport, address) as teacher:
        run = teacher.run(run_id)
        config = LearnerConfig.for_run(run.spec, log_dir=tmp_path / "logs")
        with RecordingLearner(config, teacher.curriculum(run_id)) as learner:
            last = train_run(teacher, run_id, learner, checkpoint_dir=tmp_path / "ckpt")
            initial_lr = (
                config.model_dump().get("actor_lr") or learner.algo._cfgs.model_cfgs.actor.lr
            )
    assert last.stop and last.status == "finished"

    progression = httpx.get(f"{shared_teacher.url}/runs/{run_id}/progression").json()
    assert [p["task_id"] for p in progression["points"]] == [0, 0, 1]
    assert all(p["episodes"] >= 1 for p in progression["points"])
    assert [t["after"] for t in progression["transitions"] if t["kind"] == "task"] == ["1"]

    build, switch = learner.switches  # the first switch builds the learner on task 0
    assert build["task"] == 0 and switch["task"] == 1
    assert switch["flags"] == (on_change["reset_lr"], on_change["keep_multiplier"])
    for before, after in zip(switch["before"]["actor"], switch["after"]["actor"], strict=True):
        assert torch.equal(before, after), "the networks carry over the switch"
    before, after = switch["before"], switch["after"]
    assert before["lr"] < initial_lr, "two epochs of linear decay happened before the switch"
    if on_change["reset_lr"]:
        assert after["lr"] == pytest.approx(initial_lr)
    else:
        assert after["lr"] == before["lr"]
    if on_change["keep_multiplier"]:
        assert after["multiplier"] == before["multiplier"]
        assert before["multiplier"] != pytest.approx(0.1), "the multiplier had moved"
    else:
        assert after["multiplier"] == pytest.approx(0.1)


def test_trainer_killed_after_epoch_two_resumes(
    shared_teacher: TeacherProcess, tmp_path: Path
) -> None:
    run_id = new_run(shared_teacher.url, epoch_budget=4)
    command = worker_command(
        run_id, shared_teacher.zenoh, str(tmp_path), (sys.executable, "-m", "service.cli")
    )
    first = subprocess.run(
        [*command, "--max-epochs", "2"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert first.returncode == 0, first.stdout + first.stderr
    assert httpx.get(f"{shared_teacher.url}/runs/{run_id}").json()["next_epoch"] == 2
    assert (tmp_path / run_id / "checkpoint").is_dir()
    second = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "finished" in second.stdout
    points = httpx.get(f"{shared_teacher.url}/runs/{run_id}/progression").json()["points"]
    assert [p["epoch"] for p in points] == [0, 1, 2, 3]
    assert [p["task_id"] for p in points] == [0, 0, 1, 1]
