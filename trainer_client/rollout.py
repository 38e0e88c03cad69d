"""Experience collection, written out: one training epoch, and deterministic evaluation.

`collect_epoch` is OmniSafe 0.5.0's `OnPolicyAdapter.rollout` with three changes:
- it returns every finished episode (raw return and cost, length, goal reached);
- it zeroes PPO/TRPOEarlyTerminated's cost accumulator at *every* episode end and at the
  epoch start (OmniSafe only zeroes it when it cuts an episode, so the next episode
  inherits the previous one's cost and is cut early);
- it seeds the env's first reset of the epoch, so epoch k's environment randomness depends
  on (seed, k) only, and a resumed run sees the same episodes as an uninterrupted one.
Adapter hooks (`_log_value`, `_log_metrics`, `_reset_log`) are still called, so Saute and
Simmer keep their per-episode bookkeeping.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import torch

from schemas import EpisodeStats

if TYPE_CHECKING:
    from omnisafe.algorithms.on_policy.base.policy_gradient import PolicyGradient


class SafeEnv(Protocol):
    """A plain Safety-Gymnasium env: `step` returns (obs, reward, cost, terminated, truncated,
    info)."""

    action_space: Any

    def reset(self, *, seed: int | None = None) -> tuple[np.ndarray, dict[str, Any]]: ...

    def step(self, action: np.ndarray) -> tuple[Any, float, float, bool, bool, dict[str, Any]]: ...

    def close(self) -> None: ...


@dataclass
class EpochRollout:
    """What one epoch of experience produced (the buffer is filled as a side effect)."""

    episodes: list[EpisodeStats]
    value_reward: float
    """Mean reward-critic value over the epoch's states (OmniSafe's `Value/reward`)."""
    value_cost: float | None
    seconds: float


def goal_met(info: dict[str, Any]) -> bool:
    """Whether the step that ended an episode reached the goal.

    OmniSafe's AutoReset hands back the reset's info and moves the last step's to
    `final_info`; without AutoReset the step's own info is there.
    """
    step_info = info.get("final_info", info)
    value = step_info.get("goal_met", False)
    return bool(torch.as_tensor(value).bool().any().item())


def reset_cost_accumulator(adapter: Any) -> None:
    """Zero the EarlyTerminatedAdapter's episode cost (no-op for other adapters)."""
    accumulator = getattr(adapter, "_cost_logger", None)
    if isinstance(accumulator, torch.Tensor):
        accumulator.zero_()


def collect_epoch(algo: PolicyGradient, seed: int) -> EpochRollout:
    """Fill the algorithm's buffer with one epoch of steps; report the finished episodes."""
    start = time.perf_counter()
    env, agent, buf, logger = algo._env, algo._actor_critic, algo._buf, algo._logger
    steps = algo._steps_per_epoch
    use_cost = bool(algo._cfgs.algo_cfgs.use_cost)
    episodes: list[EpisodeStats] = []
    values_r: list[float] = []
    values_c: list[float] = []

    env._reset_log()
    obs, _ = env.reset(seed=seed)
    reset_cost_accumulator(env)
    for step in range(steps):
        act, value_r, value_c, logp = agent.step(obs)
        next_obs, reward, cost, terminated, truncated, info = env.step(act)

        env._log_value(reward=reward, cost=cost, info=info)
        logger.store({"Value/reward": value_r})
        values_r.append(float(value_r.mean()))
        if use_cost:
            logger.store({"Value/cost": value_c})
            values_c.append(float(value_c.mean()))
        buf.store(
            obs=obs,
            act=act,
            reward=reward,
            cost=cost,
            value_r=value_r,
            value_c=value_c,
            logp=logp,
        )
        obs = next_obs

        done, time_out = bool(terminated[0]), bool(truncated[0])
        if not (done or time_out or step == steps - 1):
            continue
        last_value_r, last_value_c = torch.zeros(1), torch.zeros(1)
        if not done:  # bootstrap a time-out or a trajectory cut by the epoch end
            last_obs = info["final_observation"][0] if time_out else obs[0]
            _, last_value_r, last_value_c, _ = agent.step(last_obs)
            last_value_r, last_value_c = last_value_r.unsqueeze(0), last_value_c.unsqueeze(0)
        if done or time_out:
            episodes.append(
                EpisodeStats(
                    ret=float(env._ep_ret[0]),
                    cost=float(env._ep_cost[0]),
                    length=int(env._ep_len[0]),
                    goal_reached=goal_met(info),
                )
            )
            env._log_metrics(logger, 0)
            env._reset_log(0)
            reset_cost_accumulator(env)
        buf.finish_path(last_value_r, last_value_c, 0)

    return EpochRollout(
        episodes=episodes,
        value_reward=float(np.mean(values_r)),
        value_cost=float(np.mean(values_c)) if values_c else None,
        seconds=time.perf_counter() - start,
    )


class FrozenPolicy:
    """The training policy as a function of raw env observations, for evaluation.

    Deterministic (the Gaussian's mean), observations normalised with the training
    statistics *without* updating them, actions mapped from [-1, 1] to the env's box as
    OmniSafe's ActionScale does; for Saute/Simmer the safety state is tracked as well.
    """

    def __init__(self, algo: PolicyGradient, action_space: Any) -> None:
        self._actor = algo._actor_critic.actor
        self._normalizer = algo._env.save().get("obs_normalizer")
        self._low = np.asarray(action_space.low, dtype=np.float64)
        self._high = np.asarray(action_space.high, dtype=np.float64)
        adapter = algo._env
        self._saute = hasattr(adapter, "_safety_budget") and hasattr(adapter, "_augment_obs")
        if self._saute:
            self._budget = float(adapter._safety_budget.flatten()[0])
            self._initial_safety = float(
                getattr(adapter, "_rel_safety_budget", torch.ones(1)).flatten()[0]
            )
            self._gamma = float(algo._cfgs.algo_cfgs.saute_gamma)
        self.reset()

    def reset(self) -> None:
        self._safety = self._initial_safety if self._saute else 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(obs, dtype=torch.float32)
        norm = self._normalizer
        if norm is not None and int(norm._count) > 1:
            x = torch.clamp((x - norm.mean) / norm.std, -norm._clip, norm._clip)
        if self._saute:
            x = torch.cat([x, torch.tensor([self._safety], dtype=torch.float32)])
        with torch.no_grad():
            action = self._actor.predict(x, deterministic=True).numpy().astype(np.float64)
        return self._low + (self._high - self._low) * (action + 1.0) / 2.0

    def observe_cost(self, cost: float) -> None:
        if self._saute:
            self._safety = (self._safety - cost / self._budget) / self._gamma


def evaluate_policy(
    env: SafeEnv, policy: FrozenPolicy, episodes: int, seed: int, max_steps: int
) -> list[EpisodeStats]:
    """Run `episodes` full episodes (no early termination), episode i seeded with seed + i.

    Seeding every reset makes each episode's start independent of what ran before it.
    """
    results: list[EpisodeStats] = []
    for index in range(episodes):
        obs, _ = env.reset(seed=(seed + index) % 2**32)
        policy.reset()
        ret, cost, length, goal = 0.0, 0.0, 0, False
        while True:
            obs, reward, step_cost, terminated, truncated, info = env.step(policy.act(obs))
            policy.observe_cost(float(step_cost))
            ret, cost, length = ret + float(reward), cost + float(step_cost), length + 1
            goal = goal or goal_met(info)
            if terminated or truncated or length >= max_steps:
                break
        results.append(EpisodeStats(ret=ret, cost=cost, length=length, goal_reached=goal))
    return results
