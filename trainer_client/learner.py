"""The OmniSafe curriculum learner: one set of networks trained across a curriculum's tasks.

Thesis 6.3.4-6.3.5 (SPEC 7): keep the networks at a task change, restart the learning-rate
decay and keep the Lagrange multiplier, each behind a flag for the ablations. OmniSafe's
`learn()` cannot do that (it runs all epochs and closes everything at the end), so this
class builds the algorithm once and drives each epoch itself:

    rollout (rollout.collect_epoch) -> algo._update() -> LR scheduler step

A task change sets the new task on the same env (`set_task` through OmniSafe's wrappers),
optionally restarts the LR schedule and resets the multiplier, and always clears the
50-episode window that Lagrangian updates read Jc from, so the previous task's episodes do
not leak into the new task's constraint estimate.

Algorithms without an actor optimizer (CPO, PCPO, TRPO, OnCRPO...) ignore `reset_lr`;
algorithms without a multiplier (PPO, CPO, PCPO, OnCRPO, P3O, IPO, Saute, Simmer...) ignore
`keep_multiplier`.

Seeding: the algorithm is seeded once from `config.seed` (OmniSafe's `seed_all`); the
training env's first reset of epoch k is seeded from (seed, k) and evaluation after epoch k
from (seed, k) on another stream, so a run resumed from a checkpoint sees the same
environments as an uninterrupted one. The env is reset once right after it is built or
switched, so the model compile (which draws extra random numbers) never falls into a
seeded reset. One learner per process: OmniSafe seeds global RNGs.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from schemas import CurriculumSpec, EpisodeStats, LearnerStats, RunCreate, TaskSpec
from trainer_client import algorithms as alg
from trainer_client import checkpoint as ckpt
from trainer_client.rollout import (
    EpochRollout,
    FrozenPolicy,
    SafeEnv,
    collect_epoch,
    evaluate_policy,
)

if TYPE_CHECKING:
    from omnisafe.algorithms.on_policy.base.policy_gradient import PolicyGradient

log = logging.getLogger(__name__)

TRAIN_STREAM, EVAL_STREAM = 0, 1


class LearnerConfig(BaseModel):
    """How to build and train the OmniSafe learner (thesis 6.2 defaults: the tuned PPOLag)."""

    model_config = ConfigDict(extra="forbid")

    algo: str = Field(
        default="PPOLag",
        description="OmniSafe on-policy algorithm: PPOLag, FOCOPS, CUP, PPOEarlyTerminated, "
        "CPO, PPO, OnCRPO, PCPO, ...",
    )
    seed: int = Field(default=0, ge=0, le=2**32 - 1, description="Seeds networks and envs.")
    epochs: int = Field(
        default=500,
        ge=1,
        description="Planned epochs of the run: the actor LR decays linearly to 0 over this "
        "many epochs (a restart at a task change decays over as many again).",
    )
    steps_per_epoch: int = Field(
        default=1000,
        ge=1,
        description="Env steps per epoch; at least the episode length, so every epoch "
        "finishes an episode (Lagrangian updates need one).",
    )
    hidden_sizes: list[int] = Field(
        default_factory=lambda: [256, 256],
        min_length=1,
        description="Hidden layer widths of actor and critics.",
    )
    update_iters: int = Field(default=1, ge=1, description="Passes over the epoch's data.")
    lagrangian_multiplier_init: float = Field(
        default=0.1, ge=0, description="Initial Lagrange multiplier (Lagrangian algorithms)."
    )
    lambda_lr: float = Field(
        default=0.01, gt=0, description="Learning rate of the Lagrange multiplier."
    )
    cost_limit: float = Field(default=5.0, ge=0, description="alpha: per-episode cost limit.")
    device: str = Field(default="cpu", description="Torch device.")
    torch_threads: int = Field(default=1, ge=1, description="Torch CPU threads.")
    log_dir: Path = Field(
        default=Path("runs/omnisafe"),
        description="Parent of OmniSafe's log dirs; each learner makes a fresh one inside.",
    )
    use_tensorboard: bool = Field(default=False, description="Let OmniSafe write tensorboard.")
    omnisafe_console: bool = Field(
        default=False, description="Show OmniSafe's console tables and progress bars."
    )
    omnisafe_cfgs: dict[str, Any] = Field(
        default_factory=dict,
        description="Extra OmniSafe custom_cfgs, merged last, e.g. "
        '{"algo_cfgs": {"batch_size": 128}} (expert use; unknown keys are rejected).',
    )

    @classmethod
    def for_run(cls, spec: RunCreate, **fields: Any) -> LearnerConfig:
        """The config for a run: seed, budget, epoch size and cost limit from its spec."""
        base = {
            "seed": spec.seed,
            "epochs": spec.epoch_budget,
            "steps_per_epoch": spec.steps_per_epoch,
            "cost_limit": spec.cost_limit,
        }
        if "algo" in spec.labels:
            base["algo"] = spec.labels["algo"]
        return cls(**(base | fields))


class TaskEnvironments(Protocol):
    """How the learner reaches a curriculum's environments (injected for tests)."""

    def env_id(self, task: TaskSpec) -> str:
        """The OmniSafe env id to build the algorithm on when training starts on `task`."""
        ...

    def set_task(self, env: Any, task: TaskSpec) -> None:
        """Switch the (OmniSafe-wrapped) training env to `task`."""
        ...

    def make_eval_env(self, task: TaskSpec, seed: int) -> SafeEnv:
        """A plain Safety-Gymnasium env of `task` for evaluation."""
        ...


class CurriculumEnvs:
    """`TaskEnvironments` of `trainer_client.envs`: registered tasks, `set_task` on the CMDP."""

    def __init__(self, curriculum: CurriculumSpec) -> None:
        from trainer_client import envs

        self._envs = envs
        self._curriculum = curriculum
        envs.register_curriculum(curriculum)

    def env_id(self, task: TaskSpec) -> str:
        return self._envs.env_id(self._curriculum.name, task.id)

    def set_task(self, env: Any, task: TaskSpec) -> None:
        env.set_task(task)

    def make_eval_env(self, task: TaskSpec, seed: int) -> SafeEnv:
        return self._envs.make_task_env(task, seed)


def derive_seed(seed: int, stream: int, epoch: int) -> int:
    """A 32-bit seed for (stream, epoch), independent across streams and epochs."""
    return int(np.random.SeedSequence([seed, stream, epoch]).generate_state(1)[0])


class CurriculumLearner:
    """Implements `trainer_client.loop.Learner` with an OmniSafe on-policy algorithm.

    The algorithm is built lazily on the first task (`switch_task`, `train_epoch` or
    `load_checkpoint`), so a resumed learner is built directly on its checkpoint's task.
    """

    def __init__(
        self,
        config: LearnerConfig,
        curriculum: CurriculumSpec,
        envs: TaskEnvironments | None = None,
    ) -> None:
        self.config = config
        self.curriculum = curriculum
        self.envs = envs if envs is not None else CurriculumEnvs(curriculum)
        self.current_task: int | None = None
        """The task the env is set to (None until the algorithm is built)."""
        self.epoch = 0
        """Epochs trained so far, i.e. the index of the next epoch."""
        self._algo: PolicyGradient | None = None
        self._eval_envs: dict[int, SafeEnv] = {}
        self._started = time.perf_counter()

    # ---- state ----------------------------------------------------------------------------

    @property
    def algo(self) -> PolicyGradient:
        """The OmniSafe algorithm (built on first use)."""
        if self._algo is None:
            raise RuntimeError("the learner has no algorithm yet: switch_task or train first")
        return self._algo

    @property
    def log_dir(self) -> Path | None:
        return None if self._algo is None else Path(self._algo.logger.log_dir)

    @property
    def learning_rate(self) -> float | None:
        return None if self._algo is None else alg.actor_learning_rate(self._algo)

    @property
    def lagrange_multiplier(self) -> float | None:
        return None if self._algo is None else alg.multiplier(self._algo)

    # ---- curriculum -----------------------------------------------------------------------

    def switch_task(self, task_id: int, reset_lr: bool, keep_multiplier: bool) -> None:
        """Train on `task_id` from the next epoch on, keeping the networks.

        Always clears the episode windows (Jc). The first call builds the algorithm; the
        flags are moot then (everything is fresh).
        """
        task = self._task(task_id)
        if self._algo is None:
            self._build(task)
            return
        self._set_task(task)
        if reset_lr:
            alg.reset_lr_schedule(self._algo, self.config.epochs)
        if not keep_multiplier:
            alg.reset_multiplier(self._algo)
        alg.clear_episode_windows(self._algo)
        log.info(
            "epoch %d: task %d (%s), reset_lr=%s keep_multiplier=%s -> lr=%s multiplier=%s",
            self.epoch,
            task.id,
            task.name,
            reset_lr,
            keep_multiplier,
            self.learning_rate,
            self.lagrange_multiplier,
        )

    def train_epoch(self, task_id: int) -> tuple[list[EpisodeStats], LearnerStats]:
        """One epoch of `steps_per_epoch` steps and one update; the finished episodes.

        Episodes cut by the epoch end are not reported (nor counted in Jc).
        """
        if self._algo is None:
            self._build(self._task(task_id))
        elif task_id != self.current_task:
            raise ValueError(
                f"learner is on task {self.current_task}, asked to train task {task_id}: "
                "call switch_task first"
            )
        algo = self.algo
        rollout = collect_epoch(algo, derive_seed(self.config.seed, TRAIN_STREAM, self.epoch))
        lr_used = alg.actor_learning_rate(algo)

        update_start = time.perf_counter()
        skipped = alg.episodes_in_window(algo) == 0
        if skipped:  # unreachable while steps_per_epoch >= episode length (checked)
            log.warning("epoch %d finished no episode: Jc undefined, update skipped", self.epoch)
            algo._buf.get()  # drain the buffer for the next epoch
        else:
            with alg.quiet(not self.config.omnisafe_console):
                algo._update()
        if algo._cfgs.model_cfgs.exploration_noise_anneal:
            algo._actor_critic.annealing(self.epoch)
        alg.step_lr_schedule(algo)
        update_seconds = time.perf_counter() - update_start

        stats = self._stats(rollout, lr_used, update_seconds, skipped)
        self._dump(rollout.seconds, update_seconds)
        log.debug(
            "epoch %d task %d: %d episodes, rollout %.2fs update %.2fs",
            self.epoch,
            self.current_task,
            len(rollout.episodes),
            rollout.seconds,
            update_seconds,
        )
        self.epoch += 1
        return rollout.episodes, stats

    def evaluate(self, task_id: int, episodes: int = 5) -> list[EpisodeStats]:
        """`episodes` deterministic episodes on `task_id` (no early termination).

        Uses the training observation normaliser without updating it, and leaves the global
        RNGs as they were, so evaluating does not change the training that follows.
        """
        task = self._task(task_id)
        if self._algo is None:  # e.g. a resume without checkpoint that evaluates first
            self._build(task)
        algo = self.algo
        seed = derive_seed(self.config.seed, EVAL_STREAM, self.epoch)
        with ckpt.preserved_rng():
            env = self._eval_env(task, seed)
            policy = FrozenPolicy(algo, env.action_space)
            max_steps = _episode_length(task) or alg.time_limit(algo) or 1000
            return evaluate_policy(env, policy, episodes, seed, max_steps)

    # ---- checkpoints ----------------------------------------------------------------------

    def save_checkpoint(self, directory: Path, extra: dict[str, Any] | None = None) -> None:
        """Atomically write everything a resume needs (plus `extra`) to `directory`."""
        payload = {
            "format": ckpt.FORMAT_VERSION,
            "algo": self.config.algo,
            "config": self.config.model_dump(mode="json"),
            "epoch": self.epoch,
            "task_id": self.current_task,
            "state": ckpt.algorithm_state(self.algo),
            "rng": ckpt.rng_state(),
            "extra": extra or {},
        }
        ckpt.atomic_save(payload, ckpt.checkpoint_path(directory))

    def load_checkpoint(self, directory: Path) -> dict[str, Any] | None:
        """Restore the checkpoint in `directory`; its `extra`, or None if there is none."""
        if not ckpt.has_checkpoint(directory):
            return None
        path = ckpt.checkpoint_path(directory)
        payload = ckpt.load(path)
        if payload["algo"] != self.config.algo:
            raise ckpt.CheckpointError(
                f"{path} is a {payload['algo']} checkpoint, this learner runs {self.config.algo}"
            )
        current = self.config.model_dump(mode="json", exclude={"log_dir", "omnisafe_console"})
        changed = {key for key, value in current.items() if payload["config"].get(key) != value}
        if changed:
            log.warning("resuming %s with a changed config: %s", path, sorted(changed))
        task = self._task(payload["task_id"])
        if self._algo is None:
            self._build(task)
        elif task.id != self.current_task:
            self._set_task(task)
        ckpt.load_algorithm_state(self.algo, payload["state"])
        ckpt.set_rng_state(payload["rng"])
        self.epoch = int(payload["epoch"])
        log.info("resumed %s at epoch %d on task %d", path, self.epoch, task.id)
        return payload["extra"]

    def close(self) -> None:
        """Close the envs and OmniSafe's log files."""
        for env in self._eval_envs.values():
            env.close()
        self._eval_envs.clear()
        if self._algo is not None:
            self._algo._env.close()
            self._algo._env._eval_env.close()  # built by OmniSafe, unused by us
            self._algo.logger.close()
            self._algo = None

    def __enter__(self) -> CurriculumLearner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- plumbing -------------------------------------------------------------------------

    def _task(self, task_id: int) -> TaskSpec:
        if not 0 <= task_id < len(self.curriculum.tasks):
            raise ValueError(f"task {task_id} is not a task of {self.curriculum.name!r}")
        return self.curriculum.tasks[task_id]

    def _check_episode_length(self, length: int | None) -> None:
        if length is not None and length > self.config.steps_per_epoch:
            raise ValueError(
                f"episodes of {length} steps never finish in a {self.config.steps_per_epoch}-"
                "step epoch (Lagrangian updates need a finished episode per epoch)"
            )

    def _build(self, task: TaskSpec) -> None:
        length = _episode_length(task)
        self._check_episode_length(length)
        env_id = self.envs.env_id(task)
        start = time.perf_counter()
        self._algo = alg.build_algorithm(self.config, env_id, length or 1000)
        if length is not None:  # Saute/Simmer hard-code a 1000-step TimeLimit
            alg.set_time_limit(self._algo, length)
        self._check_episode_length(alg.time_limit(self._algo))
        alg.base_env(self._algo).reset()  # compile now, not in epoch 0's seeded reset
        self.current_task = task.id
        log.info(
            "built %s on %s (task %d) in %.1fs, logs in %s",
            self.config.algo,
            env_id,
            task.id,
            time.perf_counter() - start,
            self.log_dir,
        )

    def _set_task(self, task: TaskSpec) -> None:
        length = _episode_length(task)
        self._check_episode_length(length)
        self.envs.set_task(alg.train_env(self.algo), task)
        if length is not None:
            alg.set_time_limit(self.algo, length)
        alg.base_env(self.algo).reset()  # (re)compile now, not in the next seeded reset
        self.current_task = task.id

    def _eval_env(self, task: TaskSpec, seed: int) -> SafeEnv:
        if task.id not in self._eval_envs:
            env = self.envs.make_eval_env(task, seed)
            env.reset(seed=seed)  # compile once, so every evaluation resets the same way
            self._eval_envs[task.id] = env
        return self._eval_envs[task.id]

    def _stats(
        self, rollout: EpochRollout, lr: float | None, update_seconds: float, skipped: bool
    ) -> LearnerStats:
        """The multiplier after the update, the LR the update used, the critic's estimate."""
        algo = self.algo
        extra = {
            "value_cost": rollout.value_cost,
            "kl": alg.logged_mean(algo, "Train/KL"),
            "entropy": alg.logged_mean(algo, "Train/Entropy"),
            "loss_pi": alg.logged_mean(algo, "Loss/Loss_pi"),
            "loss_reward_critic": alg.logged_mean(algo, "Loss/Loss_reward_critic"),
            "loss_cost_critic": alg.logged_mean(algo, "Loss/Loss_cost_critic"),
            "window_episodes": float(alg.episodes_in_window(algo)),
            "update_skipped": float(skipped),
            "rollout_seconds": rollout.seconds,
            "update_seconds": update_seconds,
        }
        value = rollout.value_reward
        return LearnerStats(
            lagrange_multiplier=self.lagrange_multiplier,
            learning_rate=lr,
            value_estimate=value if math.isfinite(value) else None,
            extra=_finite(extra),
        )

    def _dump(self, rollout_seconds: float, update_seconds: float) -> None:
        """Write OmniSafe's progress.csv row (and empty its per-epoch lists)."""
        algo = self.algo
        steps = (self.epoch + 1) * self.config.steps_per_epoch
        algo.logger.store(
            {
                "TotalEnvSteps": steps,
                "Time/Rollout": rollout_seconds,
                "Time/Update": update_seconds,
                "Time/Epoch": rollout_seconds + update_seconds,
                "Time/FPS": self.config.steps_per_epoch / (rollout_seconds + update_seconds),
                "Time/Total": time.perf_counter() - self._started,
                "Train/Epoch": self.epoch,
                "Train/LR": self.learning_rate or 0.0,
            }
        )
        with alg.quiet(not self.config.omnisafe_console):
            algo.logger.dump_tabular()


def _episode_length(task: TaskSpec) -> int | None:
    return None if task.layout is None else task.layout.episode_length


def _finite(values: dict[str, float | None]) -> dict[str, float]:
    """Drop missing and non-finite values (wire models refuse NaN)."""
    return {k: float(v) for k, v in values.items() if v is not None and math.isfinite(v)}
