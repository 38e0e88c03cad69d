"""Build an OmniSafe on-policy algorithm and reach the state a curriculum needs.

OmniSafe's `learn()` runs every epoch at once and closes the env and the logger at the end,
so the curriculum learner builds an algorithm once and drives its per-epoch steps itself.
Everything here touches OmniSafe 0.5.0 internals (private attributes), kept in one module so
an OmniSafe upgrade has one place to check. The attributes, by algorithm family:

- every algorithm: `_actor_critic` (actor, reward critic, cost critic and their Adam
  optimizers), `_env` (the adapter and its wrappers), `_buf`, `_logger`, `_cfgs`;
- actor optimizer + LR scheduler only where `model_cfgs.actor.lr` is set (not CPO, PCPO,
  TRPO, OnCRPO, NaturalPG and the other natural-gradient variants);
- a Lagrange multiplier `_lagrange` only for the Lagrangian families: `Lagrange` (PPOLag,
  TRPOLag, RCPO, PDO, FOCOPS, CUP) or `PIDLagrangian` (CPPOPID, TRPOPID).
"""

from __future__ import annotations

import contextlib
import io
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch.optim.lr_scheduler import ConstantLR, LinearLR

from trainer_client.compat import import_omnisafe

if TYPE_CHECKING:
    from omnisafe.algorithms.on_policy.base.policy_gradient import PolicyGradient

    from trainer_client.learner import LearnerConfig

EPISODE_WINDOWS = ("Metrics/EpRet", "Metrics/EpCost", "Metrics/EpLen")
"""OmniSafe's 50-episode windows; `Metrics/EpCost` is the Jc of every Lagrangian update."""


@contextlib.contextmanager
def quiet(enabled: bool = True) -> Iterator[None]:
    """Swallow OmniSafe's console output (yaml paths, rich tables, progress bars).

    OmniSafe prints to stdout through rich; this redirects stdout process-wide while the
    block runs (the learner's own messages go through `logging`, to stderr by default).
    """
    if not enabled:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def on_policy_algorithms() -> tuple[str, ...]:
    """Names of OmniSafe's on-policy algorithms (the ones this learner can drive)."""
    omnisafe = import_omnisafe()
    return tuple(omnisafe.algorithms.ALGORITHMS["on-policy"])


def omnisafe_overrides(
    config: LearnerConfig, defaults: dict[str, Any], episode_length: int, log_dir: Path
) -> dict[str, Any]:
    """OmniSafe `custom_cfgs` for `config`, setting only keys the algorithm's yaml has.

    OmniSafe rejects unknown keys, and each family keeps the cost limit elsewhere:
    `lagrange_cfgs` (Lagrangian), `algo_cfgs.cost_limit` (CPO, PCPO, CRPO, P3O, IPO,
    early terminated) or `algo_cfgs.safety_budget` (Saute, Simmer).
    """
    algo_cfgs: dict[str, Any] = {
        "steps_per_epoch": config.steps_per_epoch,
        "update_iters": config.update_iters,
    }
    if "cost_limit" in defaults["algo_cfgs"]:
        algo_cfgs["cost_limit"] = config.cost_limit
    if "safety_budget" in defaults["algo_cfgs"]:
        algo_cfgs["safety_budget"] = config.cost_limit
        algo_cfgs["max_ep_len"] = episode_length
    if "upper_budget" in defaults["algo_cfgs"]:
        algo_cfgs["upper_budget"] = config.cost_limit
    custom: dict[str, Any] = {
        "seed": config.seed,
        "train_cfgs": {
            "device": config.device,
            "torch_threads": config.torch_threads,
            "vector_env_nums": 1,
            "parallel": 1,
            "total_steps": config.epochs * config.steps_per_epoch,
        },
        "algo_cfgs": algo_cfgs,
        "logger_cfgs": {
            "use_wandb": False,
            "use_tensorboard": config.use_tensorboard,
            "save_model_freq": 10**9,  # checkpoints are ours (see checkpoint.py)
            "log_dir": str(log_dir),
        },
        "model_cfgs": {
            "actor": {"hidden_sizes": list(config.hidden_sizes)},
            "critic": {"hidden_sizes": list(config.hidden_sizes)},
        },
    }
    lagrange = defaults.get("lagrange_cfgs")
    if lagrange is not None:
        ours = {
            "cost_limit": config.cost_limit,
            "lagrangian_multiplier_init": config.lagrangian_multiplier_init,
            "lambda_lr": config.lambda_lr,  # PID Lagrangians have no lambda_lr
        }
        custom["lagrange_cfgs"] = {k: v for k, v in ours.items() if k in lagrange}
    return _merge(custom, config.omnisafe_cfgs)


def build_algorithm(config: LearnerConfig, env_id: str, episode_length: int) -> PolicyGradient:
    """Construct (but never `learn()`) the OmniSafe algorithm on `env_id`."""
    omnisafe = import_omnisafe()
    from omnisafe.utils.config import get_default_kwargs_yaml

    if config.algo not in on_policy_algorithms():
        raise ValueError(
            f"unknown on-policy algorithm {config.algo!r}; choose from {on_policy_algorithms()}"
        )
    with quiet(not config.omnisafe_console):
        defaults = get_default_kwargs_yaml(config.algo, env_id, "on-policy").todict()
        log_dir = _unique_dir(config.log_dir, config.algo)
        custom = omnisafe_overrides(config, defaults, episode_length, log_dir)
        agent = omnisafe.Agent(config.algo, env_id, custom_cfgs=custom)
    if agent.cfgs.train_cfgs.vector_env_nums != 1:
        raise ValueError("the curriculum learner drives exactly one env (vector_env_nums=1)")
    return agent.agent


def _unique_dir(parent: Path, prefix: str) -> Path:
    """A fresh directory: OmniSafe names its own by the second, so two learners could collide."""
    parent.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path(tempfile.mkdtemp(prefix=f"{prefix}-{stamp}-", dir=parent))


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """`base` updated recursively by `extra` (neither is modified)."""
    merged = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


# ---- env ----------------------------------------------------------------------------------


def train_env(algo: PolicyGradient) -> Any:
    """The wrapped training env; OmniSafe wrappers forward public attributes (`set_task`)."""
    return algo._env._env


def base_env(algo: PolicyGradient) -> Any:
    """The innermost CMDP, below OmniSafe's wrappers (no normaliser, no auto-reset)."""
    from omnisafe.envs.wrapper import Wrapper

    env = train_env(algo)
    while isinstance(env, Wrapper):
        env = env._env
    return env


def _time_limits(algo: PolicyGradient) -> list[Any]:
    from omnisafe.envs.wrapper import TimeLimit, Wrapper

    found, env = [], train_env(algo)
    while isinstance(env, Wrapper):
        if isinstance(env, TimeLimit):
            found.append(env)
        env = env._env
    return found


def time_limit(algo: PolicyGradient) -> int | None:
    """The episode length OmniSafe's TimeLimit enforces (None without one)."""
    limits = _time_limits(algo)
    return int(limits[0]._time_limit) if limits else None


def set_time_limit(algo: PolicyGradient, steps: int) -> None:
    """OmniSafe fixes the TimeLimit at build time; a task of another length needs it moved."""
    for wrapper in _time_limits(algo):
        wrapper._time_limit = steps


# ---- learning rate --------------------------------------------------------------------------


def actor_optimizer(algo: PolicyGradient) -> torch.optim.Optimizer | None:
    """The actor's Adam, or None for natural-gradient algorithms (CPO, PCPO, TRPO...)."""
    return getattr(algo._actor_critic, "actor_optimizer", None)


def actor_learning_rate(algo: PolicyGradient) -> float | None:
    optimizer = actor_optimizer(algo)
    return None if optimizer is None else float(optimizer.param_groups[0]["lr"])


def reset_lr_schedule(algo: PolicyGradient, epochs: int) -> None:
    """Restart the actor's LR decay from the configured initial LR (no-op without an optimizer).

    A new `LinearLR` alone is not enough: its first step multiplies the *current* (decayed)
    LR, so the initial LR is written back into the optimizer first.
    """
    optimizer = actor_optimizer(algo)
    if optimizer is None:
        return
    initial_lr = float(algo._cfgs.model_cfgs.actor.lr)
    for group in optimizer.param_groups:
        group["lr"] = initial_lr
        group["initial_lr"] = initial_lr
    if algo._cfgs.model_cfgs.linear_lr_decay:
        scheduler = LinearLR(optimizer, start_factor=1.0, end_factor=0.0, total_iters=epochs)
    else:
        scheduler = ConstantLR(optimizer, factor=1.0, total_iters=epochs)
    algo._actor_critic.actor_scheduler = scheduler


def step_lr_schedule(algo: PolicyGradient) -> None:
    """One epoch of LR decay, as `PolicyGradient.learn` does after each update."""
    if actor_optimizer(algo) is not None:
        algo._actor_critic.actor_scheduler.step()


# ---- Lagrange multiplier --------------------------------------------------------------------


def multiplier(algo: PolicyGradient) -> float | None:
    """The current Lagrange multiplier, or None for algorithms without one."""
    lagrange = getattr(algo, "_lagrange", None)
    if lagrange is None:
        return None
    return float(torch.as_tensor(lagrange.lagrangian_multiplier).item())


def reset_multiplier(algo: PolicyGradient) -> None:
    """Replace the multiplier by a fresh one (initial value, new optimizer or PID state).

    Keeping it needs nothing: the object (and its Adam moments) simply stays.
    """
    lagrange = getattr(algo, "_lagrange", None)
    if lagrange is not None:
        algo._lagrange = type(lagrange)(**algo._cfgs.lagrange_cfgs)


# ---- episode windows ------------------------------------------------------------------------


def clear_episode_windows(algo: PolicyGradient) -> None:
    """Forget the previous task's episodes, so Jc (and the logged means) are the new task's."""
    for key in EPISODE_WINDOWS:
        algo._logger._data[key].clear()


def episodes_in_window(algo: PolicyGradient) -> int:
    return len(algo._logger._data["Metrics/EpCost"])


def logged_mean(algo: PolicyGradient, key: str) -> float | None:
    """Mean of what the algorithm stored under `key` this epoch (None if nothing or absent)."""
    values = algo._logger._data.get(key)
    if not values:
        return None
    return float(sum(values) / len(values))
