"""The OmniSafe curriculum learner on the real curriculum tasks (short episodes for speed).

Every test trains real OmniSafe epochs; episodes are cut to `STEPS` steps (the layouts allow
a shorter `episode_length`) so that a 250-step epoch still finishes an episode.
"""

from pathlib import Path
from typing import Any

import pytest
import torch

from schemas import CurriculumSpec
from schemas.catalog import load_curricula
from trainer_client import algorithms as alg
from trainer_client.learner import CurriculumLearner, LearnerConfig

pytestmark = pytest.mark.slow

STEPS = 250
EPOCHS = 10
LR = 3e-4  # OmniSafe's default actor LR for the PPO family
MAIN = ["PPOLag", "FOCOPS", "CUP", "PPOEarlyTerminated", "CPO", "PPO", "OnCRPO", "PCPO"]


@pytest.fixture(scope="module")
def curriculum() -> CurriculumSpec:
    """The main curriculum with `STEPS`-step episodes, under its own name (own env ids)."""
    main = load_curricula()["main"]
    tasks = [
        task.model_copy(update={"layout": task.layout.model_copy(update={"episode_length": STEPS})})
        for task in main.tasks
    ]
    return main.model_copy(update={"name": "learner-test", "tasks": tasks})


def _learner(tmp_path: Path, curriculum: CurriculumSpec, **fields: Any) -> CurriculumLearner:
    fields = {"steps_per_epoch": STEPS, "epochs": EPOCHS, "log_dir": tmp_path / "logs"} | fields
    return CurriculumLearner(LearnerConfig(**fields), curriculum)


def _tensors(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {name: value.detach().clone() for name, value in module.state_dict().items()}


def _same(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _state(learner: CurriculumLearner) -> dict[str, Any]:
    """Everything a resume must restore, as comparable values."""
    algo = learner.algo
    ac = algo._actor_critic
    return {
        "actor_critic": _tensors(ac),
        "optimizers": [
            repr(getattr(ac, name).state_dict())
            for name in ("actor_optimizer", "reward_critic_optimizer", "cost_critic_optimizer")
        ],
        "scheduler": repr(ac.actor_scheduler.state_dict()),
        "multiplier": learner.lagrange_multiplier,
        "multiplier_optimizer": repr(algo._lagrange.lambda_optimizer.state_dict()),
        "normalizer": _tensors(algo._env.save()["obs_normalizer"]),
        "windows": [list(algo._logger._data[key]) for key in alg.EPISODE_WINDOWS],
        "epoch": learner.epoch,
        "task": learner.current_task,
    }


def _equal_states(a: dict[str, Any], b: dict[str, Any]) -> bool:
    tensors = ("actor_critic", "normalizer")
    return all(_same(a[k], b[k]) for k in tensors) and all(
        a[k] == b[k] for k in a if k not in tensors
    )


def test_one_ppolag_epoch_reports_finished_episodes(
    tmp_path: Path, curriculum: CurriculumSpec
) -> None:
    with _learner(tmp_path, curriculum) as learner:
        episodes, stats = learner.train_epoch(0)
        cfgs = learner.algo._cfgs
        log_dir = learner.log_dir
        lr_after = learner.learning_rate

    assert episodes, "every epoch finishes at least one episode"
    assert sum(e.length for e in episodes) <= STEPS
    for episode in episodes:
        assert 1 <= episode.length <= STEPS
        assert episode.cost >= 0
        assert -15 < episode.ret < 25  # progress towards the goal (< 15 m) + 10 at the goal
        assert episode.ret > 10 or not episode.goal_reached  # the goal pays 10 once
    # The thesis' PPOLag settings reached OmniSafe.
    assert cfgs.model_cfgs.actor.hidden_sizes == [256, 256]
    assert cfgs.algo_cfgs.update_iters == 1
    assert cfgs.lagrange_cfgs.cost_limit == 5.0
    # One Adam step of lr 0.01 from 0.1, towards the constraint.
    mean_cost = sum(e.cost for e in episodes) / len(episodes)
    assert stats.lagrange_multiplier == pytest.approx(0.11 if mean_cost > 5 else 0.09, abs=1e-5)
    assert stats.learning_rate == pytest.approx(LR)
    assert lr_after == pytest.approx(LR * (1 - 1 / EPOCHS))
    assert stats.value_estimate is not None
    assert stats.extra["rollout_seconds"] > 0
    assert log_dir is not None and log_dir.is_relative_to(tmp_path / "logs")
    assert not list(log_dir.rglob("events.out.tfevents*")), "tensorboard is off by default"


def test_task_change_keeps_networks_restarts_lr_and_keeps_multiplier(
    tmp_path: Path, curriculum: CurriculumSpec
) -> None:
    with _learner(tmp_path, curriculum) as learner:
        learner.train_epoch(0)
        learner.train_epoch(0)
        algo = learner.algo
        actor, critics = _tensors(algo._actor_critic.actor), _tensors(algo._actor_critic)
        multiplier, lagrange = learner.lagrange_multiplier, algo._lagrange
        assert learner.learning_rate == pytest.approx(LR * (1 - 2 / EPOCHS))
        assert alg.episodes_in_window(algo) > 0

        learner.switch_task(1, reset_lr=True, keep_multiplier=True)

        assert _same(_tensors(algo._actor_critic.actor), actor)
        assert _same(_tensors(algo._actor_critic), critics)
        assert learner.learning_rate == pytest.approx(LR)
        assert learner.lagrange_multiplier == multiplier
        assert algo._lagrange is lagrange  # Adam moments carry over too
        assert alg.episodes_in_window(algo) == 0  # no episode of task 0 left in Jc
        assert alg.train_env(algo).current_task.id == 1  # through the wrappers

        episodes, stats = learner.train_epoch(1)
        assert alg.episodes_in_window(algo) == len(episodes)
        assert stats.learning_rate == pytest.approx(LR)
        assert learner.learning_rate == pytest.approx(LR * (1 - 1 / EPOCHS))  # decays anew


def test_task_change_with_flags_flipped_keeps_lr_and_resets_multiplier(
    tmp_path: Path, curriculum: CurriculumSpec
) -> None:
    with _learner(tmp_path, curriculum) as learner:
        learner.train_epoch(0)
        learner.train_epoch(0)
        algo = learner.algo
        actor, lagrange = _tensors(algo._actor_critic.actor), algo._lagrange
        lr = learner.learning_rate
        assert learner.lagrange_multiplier != pytest.approx(0.1)

        learner.switch_task(1, reset_lr=False, keep_multiplier=False)

        assert _same(_tensors(algo._actor_critic.actor), actor)
        assert learner.learning_rate == lr
        assert learner.lagrange_multiplier == pytest.approx(0.1)
        assert algo._lagrange is not lagrange
        assert algo._lagrange.lambda_optimizer.state_dict()["state"] == {}  # fresh Adam
        assert alg.episodes_in_window(algo) == 0
        episodes, _ = learner.train_epoch(1)
        assert episodes


def test_evaluate_runs_deterministic_episodes_on_the_given_task(
    tmp_path: Path, curriculum: CurriculumSpec
) -> None:
    target = curriculum.target
    with _learner(tmp_path, curriculum) as learner:
        learner.train_epoch(0)
        normalizer = learner.algo._env.save()["obs_normalizer"]
        before, rng = _tensors(normalizer), torch.get_rng_state()

        first = learner.evaluate(target, episodes=3)
        again = learner.evaluate(target, episodes=3)

        assert len(first) == 3
        assert first == again  # deterministic actions, seeded from (seed, epoch)
        assert all(1 <= e.length <= STEPS and e.cost >= 0 for e in first)
        assert learner._eval_envs[target].task_spec.id == target
        assert _same(_tensors(normalizer), before), "evaluation must not update the normaliser"
        assert torch.equal(torch.get_rng_state(), rng)
        assert learner.current_task == 0  # training stays on its task


def test_checkpoint_round_trip_restores_everything_and_training_continues_exactly(
    tmp_path: Path, curriculum: CurriculumSpec
) -> None:
    directory = tmp_path / "run"
    with _learner(tmp_path, curriculum) as original:
        original.train_epoch(0)
        original.switch_task(1, reset_lr=True, keep_multiplier=True)
        original.train_epoch(1)
        original.save_checkpoint(directory, {"pending": {"epoch": 1}})
        saved = _state(original)
        next_episodes, _ = original.train_epoch(1)
        continued = _state(original)
        first_log_dir = original.log_dir

    with _learner(tmp_path, curriculum) as resumed:
        assert resumed.load_checkpoint(directory) == {"pending": {"epoch": 1}}
        assert _equal_states(_state(resumed), saved)
        assert resumed.epoch == 2 and resumed.current_task == 1
        episodes, _ = resumed.train_epoch(1)
        assert episodes == next_episodes  # same envs (seeded per epoch) and same RNG
        assert _equal_states(_state(resumed), continued)
        assert resumed.log_dir != first_log_dir


@pytest.mark.parametrize("algo", MAIN)
def test_main_algorithms_train_an_epoch_on_a_curriculum_task(
    tmp_path: Path, curriculum: CurriculumSpec, algo: str
) -> None:
    with _learner(tmp_path, curriculum, algo=algo, hidden_sizes=[64, 64]) as learner:
        learner.switch_task(2, reset_lr=True, keep_multiplier=True)
        episodes, stats = learner.train_epoch(2)
    assert episodes and all(e.length <= STEPS for e in episodes)
    assert (stats.lagrange_multiplier is not None) == (algo in {"PPOLag", "FOCOPS", "CUP"})
