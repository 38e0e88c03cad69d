"""The learner on a scripted CMDP: exact episode costs, so OmniSafe quirks show precisely.

`CountingEnv` costs 1 per step and reaches its "goal" after `GOAL_STEP` steps, so every
episode's cost equals its length. Real OmniSafe algorithms and updates, no simulator: this
covers PPOEarlyTerminated's cost accumulator and a smoke run of every on-policy algorithm.
"""

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
import torch

from schemas import Circle, CurriculumSpec, RunCreate, StartRegion, TaskLayout, TaskSpec
from trainer_client import checkpoint as ckpt
from trainer_client.compat import import_omnisafe
from trainer_client.learner import CurriculumLearner, LearnerConfig

omnisafe = import_omnisafe()
from omnisafe.envs.core import CMDP, env_register  # noqa: E402
from omnisafe.typing import Box  # noqa: E402

ENV_ID = "SafestepTestCounting-v0"
GOAL_STEP = 4
TIME_LIMIT = 10
WITH_MULTIPLIER = {"PPOLag", "TRPOLag", "RCPO", "PDO", "FOCOPS", "CUP", "CPPOPID", "TRPOPID"}


@env_register
class CountingEnv(CMDP):
    """44-dim observations (like the navigation tasks), cost 1 per step, goal at step 4."""

    _support_envs: ClassVar[list[str]] = [ENV_ID]
    need_auto_reset_wrapper = True
    need_time_limit_wrapper = True

    def __init__(self, env_id: str, num_envs: int = 1, device: Any = "cpu", **kwargs: Any):
        super().__init__(env_id)
        self._num_envs = 1
        self._observation_space = Box(low=-1.0, high=1.0, shape=(44,))
        self._action_space = Box(low=-1.0, high=1.0, shape=(2,))
        self._metadata = {}
        self._t = 0
        self.task: TaskSpec | None = None

    @property
    def max_episode_steps(self) -> int:
        return TIME_LIMIT

    def set_task(self, task: TaskSpec) -> None:
        self.task = task

    def step(self, action: torch.Tensor) -> tuple[Any, ...]:
        self._t += 1
        goal = self._t >= GOAL_STEP
        obs = torch.full((44,), self._t / TIME_LIMIT) + 0.01 * action.sum()
        info = {"goal_met": goal}
        return (
            obs,
            torch.tensor(0.5),
            torch.tensor(1.0),
            torch.tensor(goal),
            torch.tensor(False),
            info,
        )

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        self._t = 0
        return torch.zeros(44), {}

    def set_seed(self, seed: int) -> None:
        self.reset(seed=seed)

    def render(self) -> None:
        return None

    def close(self) -> None:
        return None


class CountingEnvs:
    """`TaskEnvironments` for the counting env (training only)."""

    def env_id(self, task: TaskSpec) -> str:
        return ENV_ID

    def set_task(self, env: Any, task: TaskSpec) -> None:
        env.set_task(task)

    def make_eval_env(self, task: TaskSpec, seed: int) -> Any:
        return CountingSafeEnv()


class CountingSafeEnv:
    """The same dynamics with the plain Safety-Gymnasium API, for evaluation."""

    action_space = Box(low=-1.0, high=1.0, shape=(2,))

    def __init__(self) -> None:
        self._t = 0

    def reset(self, *, seed: int | None = None) -> tuple[Any, dict]:
        self._t = 0
        return np.zeros(44), {}

    def step(self, action: np.ndarray) -> tuple[Any, ...]:
        self._t += 1
        goal = self._t >= GOAL_STEP
        obs = np.full(44, self._t / TIME_LIMIT) + 0.01 * float(np.sum(action))
        return obs, 0.5, 1.0, goal, False, {"goal_met": goal}

    def close(self) -> None:
        return None


def _curriculum() -> CurriculumSpec:
    layout = TaskLayout(
        goal=Circle(x=0, y=0, radius=0.3),
        starts=[StartRegion(xmin=1, ymin=-1, xmax=2, ymax=1)],
        episode_length=TIME_LIMIT,
    )
    tasks = [TaskSpec(id=i, name=f"t{i}", layout=layout) for i in range(2)]
    return CurriculumSpec(name="counting", tasks=tasks)


def _learner(tmp_path: Path, algo: str, **fields: Any) -> CurriculumLearner:
    fields = {"steps_per_epoch": 12, "epochs": 4, "hidden_sizes": [16, 16]} | fields
    config = LearnerConfig(algo=algo, log_dir=tmp_path / "logs", **fields)
    return CurriculumLearner(config, _curriculum(), envs=CountingEnvs())


def test_early_terminated_episode_after_a_normal_end_is_not_cut(tmp_path: Path) -> None:
    with _learner(tmp_path, "PPOEarlyTerminated", cost_limit=6.0) as learner:
        episodes, _ = learner.train_epoch(0)
    # 12 steps = 3 episodes of 4 steps, each with cost 4 <= 6: none may be cut early.
    assert [e.length for e in episodes] == [GOAL_STEP] * 3
    assert [e.cost for e in episodes] == [float(GOAL_STEP)] * 3
    assert all(e.goal_reached for e in episodes)


def test_stock_early_terminated_adapter_cuts_the_next_episode(tmp_path: Path) -> None:
    """The OmniSafe 0.5.0 bug our rollout avoids; if this fails, OmniSafe fixed it."""
    with _learner(tmp_path, "PPOEarlyTerminated", cost_limit=6.0) as learner:
        learner.switch_task(0, reset_lr=False, keep_multiplier=True)
        algo = learner.algo
        with torch.no_grad():
            algo._env.rollout(12, algo._actor_critic, algo._buf, algo._logger)
        lengths = list(algo._logger._data["Metrics/EpLen"])
    assert lengths[0] == GOAL_STEP
    assert lengths[1] < GOAL_STEP  # 4 (carried over) + 3 > 6


def test_early_termination_still_ends_costly_episodes(tmp_path: Path) -> None:
    with _learner(tmp_path, "PPOEarlyTerminated", cost_limit=2.5) as learner:
        episodes, _ = learner.train_epoch(0)
    assert [e.length for e in episodes] == [3] * 4
    assert not any(e.goal_reached for e in episodes)


def test_an_epoch_shorter_than_an_episode_is_refused(tmp_path: Path) -> None:
    with (
        _learner(tmp_path, "PPOLag", steps_per_epoch=TIME_LIMIT - 1) as learner,
        pytest.raises(ValueError, match="never finish"),
    ):
        learner.train_epoch(0)


def test_task_change_sets_the_task_on_the_wrapped_cmdp(tmp_path: Path) -> None:
    with _learner(tmp_path, "PPOLag") as learner:
        learner.train_epoch(0)
        learner.switch_task(1, reset_lr=True, keep_multiplier=True)
        assert learner.current_task == 1
        cmdp = learner.algo._env._env
        assert cmdp.task is not None and cmdp.task.id == 1  # forwarded through the wrappers
        with pytest.raises(ValueError, match="switch_task"):
            learner.train_epoch(0)


@pytest.mark.parametrize("algo", sorted(omnisafe.algorithms.ALGORITHMS["on-policy"]))
def test_every_on_policy_algorithm_trains_across_a_task_change(tmp_path: Path, algo: str) -> None:
    with _learner(tmp_path, algo) as learner:
        first, stats = learner.train_epoch(0)
        learner.switch_task(1, reset_lr=True, keep_multiplier=False)
        second, _ = learner.train_epoch(1)
        evaluation = learner.evaluate(1, episodes=2)
        learner.save_checkpoint(tmp_path / "ckpt")
        assert learner.load_checkpoint(tmp_path / "ckpt") == {}
    assert first and second
    assert all(e.length <= TIME_LIMIT and e.cost == e.length for e in first + second)
    assert [(e.length, e.cost, e.goal_reached) for e in evaluation] == [(4, 4.0, True)] * 2
    assert (stats.lagrange_multiplier is not None) == (algo in WITH_MULTIPLIER)


def _parameters(learner: CurriculumLearner) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in learner.algo._actor_critic.state_dict().items()}


@pytest.mark.parametrize("algo", ["PPOLag", "CPPOPID", "PPOSimmerPID", "CPO"])
def test_resumed_training_matches_uninterrupted_training(tmp_path: Path, algo: str) -> None:
    """Multiplier, PID and Simmer-controller state, optimizers and RNGs all come back."""
    with _learner(tmp_path, algo) as original:
        original.train_epoch(0)
        original.save_checkpoint(tmp_path / "ckpt")
        original.train_epoch(0)
        expected_episodes, expected_stats = original.train_epoch(0)
        expected = _parameters(original)
    with _learner(tmp_path, algo) as resumed:
        resumed.load_checkpoint(tmp_path / "ckpt")
        resumed.train_epoch(0)
        episodes, stats = resumed.train_epoch(0)
        parameters = _parameters(resumed)
    assert episodes == expected_episodes
    assert stats.lagrange_multiplier == expected_stats.lagrange_multiplier
    assert stats.learning_rate == expected_stats.learning_rate
    assert all(torch.equal(parameters[k], expected[k]) for k in expected)


def test_a_failed_save_keeps_the_last_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    directory = tmp_path / "ckpt"
    with _learner(tmp_path, "PPOLag") as learner:
        learner.train_epoch(0)
        learner.save_checkpoint(directory, {"epoch": 0})
        learner.train_epoch(0)

        def killed_mid_write(payload: Any, file: Any) -> None:
            file.write(b"half a checkpoint")
            raise KeyboardInterrupt  # what a kill looks like from inside

        monkeypatch.setattr(ckpt.torch, "save", killed_mid_write)
        with pytest.raises(KeyboardInterrupt):
            learner.save_checkpoint(directory, {"epoch": 1})
        monkeypatch.undo()
        assert [p.name for p in directory.iterdir()] == [ckpt.CHECKPOINT_FILE]
        assert learner.load_checkpoint(directory) == {"epoch": 0}
        assert learner.epoch == 1

        (directory / f".{ckpt.CHECKPOINT_FILE}.killed.tmp").write_bytes(b"kill -9 leftovers")
        learner.save_checkpoint(directory, {"epoch": 1})
        assert [p.name for p in directory.iterdir()] == [ckpt.CHECKPOINT_FILE]


def test_a_corrupt_checkpoint_is_reported_as_such(tmp_path: Path) -> None:
    (tmp_path / ckpt.CHECKPOINT_FILE).write_bytes(b"not a checkpoint")
    with _learner(tmp_path, "PPOLag") as learner, pytest.raises(ckpt.CheckpointError):
        learner.load_checkpoint(tmp_path)


def test_loading_checks_what_is_there(tmp_path: Path) -> None:
    with _learner(tmp_path, "PPOLag") as learner:
        assert learner.load_checkpoint(tmp_path / "nothing") is None
        learner.train_epoch(0)
        learner.save_checkpoint(tmp_path / "ckpt")
    with (
        _learner(tmp_path, "CUP") as other,
        pytest.raises(ckpt.CheckpointError, match="PPOLag checkpoint"),
    ):
        other.load_checkpoint(tmp_path / "ckpt")


def test_learners_started_in_the_same_second_log_to_their_own_dirs(tmp_path: Path) -> None:
    with _learner(tmp_path, "PPO") as first, _learner(tmp_path, "PPO") as second:
        first.switch_task(0, reset_lr=True, keep_multiplier=True)
        second.switch_task(0, reset_lr=True, keep_multiplier=True)
        assert first.log_dir != second.log_dir
        assert (first.log_dir / "progress.csv").is_file()


def test_config_for_a_run_takes_the_runs_budget_and_limits() -> None:
    spec = RunCreate(seed=7, cost_limit=2.0, epoch_budget=300, labels={"algo": "CUP"})
    config = LearnerConfig.for_run(spec, update_iters=10)
    assert (config.seed, config.cost_limit, config.epochs, config.algo) == (7, 2.0, 300, "CUP")
    assert (config.steps_per_epoch, config.update_iters) == (1000, 10)
    assert LearnerConfig().model_dump(include={"hidden_sizes", "lambda_lr"}) == {
        "hidden_sizes": [256, 256],
        "lambda_lr": 0.01,
    }
