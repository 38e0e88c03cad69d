"""OmniSafe PPOLag on our task vs stock SafetyPointGoal1-v0, and the teacher's share.

1. Env steps/s of `omnisafe.Agent("PPOLag", ...).learn()` for a few 1000-step epochs on
   our target task and on stock SafetyPointGoal1-v0, with identical settings (the
   learner's defaults: 256x256, 1 update iteration, multiplier init 0.1, lr 0.01).
2. A real teacher and the curriculum learner over Zenoh: the share of epoch time spent
   talking to the teacher (report, assignment, run and curriculum queries).

    python -m bench.trainer_speed [--epochs 3]
"""

import argparse
import tempfile
import time
from pathlib import Path

import httpx
from rich.console import Console
from rich.table import Table

from schemas.catalog import load_curricula
from service.process import TeacherProcess
from trainer_client import algorithms
from trainer_client.compat import import_omnisafe, import_safety_gymnasium
from trainer_client.envs import env_id, register_curriculum
from trainer_client.learner import CurriculumLearner, LearnerConfig
from trainer_client.loop import train_run
from trainer_client.zenoh_client import ZenohTeacher

console = Console()


def omnisafe_steps_per_second(env: str, epochs: int, log_dir: Path) -> float:
    """Steps/s of OmniSafe's own learn() on `env` (construction excluded)."""
    omnisafe = import_omnisafe()
    from omnisafe.utils.config import get_default_kwargs_yaml

    config = LearnerConfig(epochs=epochs, log_dir=log_dir)
    with algorithms.quiet():
        defaults = get_default_kwargs_yaml("PPOLag", env, "on-policy").todict()
        custom = algorithms.omnisafe_overrides(config, defaults, 1000, log_dir / env)
        agent = omnisafe.Agent("PPOLag", env, custom_cfgs=custom)
        start = time.perf_counter()
        agent.learn()
    return epochs * config.steps_per_epoch / (time.perf_counter() - start)


class TimedTeacher:
    """A Teacher that adds up the seconds spent in its calls."""

    def __init__(self, inner: ZenohTeacher) -> None:
        self.inner, self.seconds, self.calls = inner, 0.0, 0

    def __getattr__(self, name: str):
        method = getattr(self.inner, name)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start
                self.calls += 1

        return timed


def teacher_share(epochs: int, tmp: Path) -> tuple[float, float, int]:
    teacher = TeacherProcess(tmp / "share.db").start()
    try:
        spec = {
            "curriculum": "main",
            "policy": {"kind": "static", "switch_epochs": [2]},
            "epoch_budget": epochs,
            "eval_every": 0,
        }
        run_id = httpx.post(teacher.url + "/runs", json=spec).json()["id"]
        httpx.post(f"{teacher.url}/runs/{run_id}/start").raise_for_status()
        with ZenohTeacher(teacher.zenoh) as client:
            timed = TimedTeacher(client)
            run = client.run(run_id)
            config = LearnerConfig.for_run(run.spec, log_dir=tmp / "share-logs")
            with CurriculumLearner(config, client.curriculum(run_id)) as learner:
                start = time.perf_counter()
                train_run(timed, run_id, learner)
                total = time.perf_counter() - start
    finally:
        teacher.stop()
    return timed.seconds, total, timed.calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--epochs", type=int, default=3)
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="safestep-trainer-bench-"))
    import_safety_gymnasium()
    main_curriculum = load_curricula()["main"]
    register_curriculum(main_curriculum)
    ours = env_id("main", main_curriculum.target)
    table = Table("env", "PPOLag env steps/s", title=f"OmniSafe learn(), {args.epochs} epochs")
    rates = {}
    for env in (ours, "SafetyPointGoal1-v0"):
        rates[env] = omnisafe_steps_per_second(env, args.epochs, tmp)
        table.add_row(env, f"{rates[env]:.0f}")
    console.print(table)
    console.print(f"speed-up: {rates[ours] / rates['SafetyPointGoal1-v0']:.1f}x")
    seconds, total, calls = teacher_share(args.epochs + 1, tmp)
    learner_rate = (args.epochs + 1) * 1000 / total
    console.print(
        f"our curriculum learner (own epoch loop) on the curriculum's tasks: "
        f"{learner_rate:.0f} env steps/s = {learner_rate / rates['SafetyPointGoal1-v0']:.1f}x "
        "stock under OmniSafe learn()"
    )
    console.print(
        f"teacher share: {seconds * 1e3:.1f} ms in {calls} calls of {total:.1f} s training "
        f"= {100 * seconds / total:.2f}% (curriculum learner over Zenoh, "
        f"{args.epochs + 1} epochs)"
    )


if __name__ == "__main__":
    main()
