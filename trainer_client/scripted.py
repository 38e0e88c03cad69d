"""A scripted learner: deterministic, instant epochs for tests, load and fault drills.

Competence on a task grows with the epochs spent on it: the goal rate rises and the cost
falls, so adaptive policies advance as with a real learner, only in microseconds. Episodes
are a pure function of (seed, epoch, task, epochs on the task), so two runs of the same
script give the same progression, whatever the transport.
"""

import json
import os
import random
import time
from pathlib import Path
from typing import Any

from schemas import EpisodeStats, LearnerStats


class ScriptedLearner:
    """Implements `trainer_client.loop.Learner` without any environment."""

    def __init__(
        self,
        seed: int = 0,
        episodes_per_epoch: int = 3,
        learn_rate: float = 0.15,
        epoch_seconds: float = 0.0,
    ) -> None:
        self.seed = seed
        self.epoch_seconds = epoch_seconds
        self.episodes_per_epoch = episodes_per_epoch
        self.learn_rate = learn_rate
        self.current_task: int | None = None
        self.epochs_on_task = 0
        self.epoch = 0
        self.switches: list[tuple[int, bool, bool]] = []

    def switch_task(self, task_id: int, reset_lr: bool, keep_multiplier: bool) -> None:
        self.switches.append((task_id, reset_lr, keep_multiplier))
        self.current_task = task_id
        self.epochs_on_task = 0

    def train_epoch(self, task_id: int) -> tuple[list[EpisodeStats], LearnerStats | None]:
        if self.epoch_seconds:
            time.sleep(self.epoch_seconds)  # to stand in for training time in fault drills
        rng = random.Random(f"{self.seed}/{self.epoch}/{task_id}/{self.epochs_on_task}")
        skill = 1 - (1 - self.learn_rate) ** (self.epochs_on_task + 1)
        episodes = []
        for _ in range(self.episodes_per_epoch):
            goal = rng.random() < skill
            cost = max(0.0, rng.gauss(12 * (1 - skill) * (1 + task_id / 3), 1.0))
            episodes.append(
                EpisodeStats(
                    ret=round(rng.gauss(10 * skill, 1.0), 6),
                    cost=round(cost, 6),
                    length=rng.randint(100, 1000),
                    goal_reached=goal,
                )
            )
        self.epochs_on_task += 1
        self.epoch += 1
        return episodes, LearnerStats(lagrange_multiplier=round(1 - skill, 6), learning_rate=3e-4)

    def evaluate(self, task_id: int, episodes: int) -> list[EpisodeStats]:
        rng = random.Random(f"eval/{self.seed}/{self.epoch}/{task_id}")
        return [
            EpisodeStats(
                ret=round(rng.uniform(0, 10), 6),
                cost=round(rng.uniform(0, 10), 6),
                length=1000,
                goal_reached=rng.random() < 0.5,
            )
            for _ in range(episodes)
        ]

    def save_checkpoint(self, directory: Path, extra: dict[str, Any]) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        state = {
            "current_task": self.current_task,
            "epochs_on_task": self.epochs_on_task,
            "epoch": self.epoch,
            "extra": extra,
        }
        tmp = directory / "scripted.json.tmp"
        tmp.write_text(json.dumps(state))
        os.replace(tmp, directory / "scripted.json")

    def load_checkpoint(self, directory: Path) -> dict[str, Any] | None:
        path = directory / "scripted.json"
        if not path.exists():
            return None
        state = json.loads(path.read_text())
        self.current_task = state["current_task"]
        self.epochs_on_task = state["epochs_on_task"]
        self.epoch = state["epoch"]
        return state["extra"]
