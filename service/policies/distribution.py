"""Distribution shifting (Wu and Tian [2016]; thesis 4.2.3 and 5.2, SPEC 6).

A categorical distribution over tasks 0..target, sampled anew every epoch. Successes
(Algorithm 1's criterion: a goal reached and mean cost <= beta * alpha) and failures
(every other epoch) are counted on the whole distribution. After `successes_to_shift`
successes, a `shift` share of each task's mass moves one task harder (the target keeps
its mass); after `failures_to_shift` failures, one task easier (task 0 keeps its mass).
Both counters reset after either shift. Like Algorithm 1, the counts are not streaks.

Sampling is pure: the generator is seeded by (run seed, number of draws so far), so a
teacher restarted from the stored state draws exactly the tasks it would have drawn.
"""

from typing import Any, ClassVar

import numpy as np
from pydantic import Field, field_validator

from schemas.policy import DistributionPolicySpec
from service.policies.adaptive import judge_epoch
from service.policies.base import BasePolicy, Decision, EpochOutcome, PolicyState

_DUST = 1e-12
"""Mass below this is float drift from repeated shifts and is dropped."""


def normalise(probs: list[float]) -> list[float]:
    """Clip negative mass and dust to zero and rescale to a sum of one."""
    clipped = [p if p > _DUST else 0.0 for p in probs]
    total = sum(clipped)
    if total <= 0:
        raise ValueError("distribution has no mass")
    return [p / total for p in clipped]


def shifted(probs: list[float], share: float, harder: bool) -> list[float]:
    """Move `share` of each task's mass one task harder (or easier), ends keeping theirs."""
    out = list(probs)
    order = range(len(probs) - 1) if harder else range(1, len(probs))
    for i in order:
        moved = share * probs[i]
        out[i] -= moved
        out[i + 1 if harder else i - 1] += moved
    return normalise(out)


class DistributionState(PolicyState):
    """The distribution, the counters towards the next shift and the draws so far."""

    probs: list[float] = Field(description="Probability of each task 0..target.")
    successes: int = Field(default=0, ge=0, description="Successful epochs since the last shift.")
    failures: int = Field(default=0, ge=0, description="Failed epochs since the last shift.")
    draws: int = Field(default=0, ge=0, description="Tasks sampled so far; seeds the next draw.")

    @field_validator("probs")
    @classmethod
    def _distribution(cls, probs: list[float]) -> list[float]:
        if not probs or any(not 0 <= p <= 1 for p in probs) or abs(sum(probs) - 1) > 1e-6:
            raise ValueError("probs must be non-negative and sum to 1")
        return probs


class DistributionPolicy(BasePolicy[DistributionPolicySpec, DistributionState]):
    """Shift a task distribution harder on success, easier on failure, sample each epoch.

    Unlike the Dirac of Algorithm 1, the agent keeps revisiting easier tasks and gets
    glimpses of harder ones (thesis 4.3 on Wu and Tian). Epochs on a task outside the
    distribution's support (after a swap) say nothing about it and are not counted.
    """

    State: ClassVar[type[PolicyState]] = DistributionState

    def initial_state(self, start_task: int, start_epoch: int) -> DistributionState:
        """All mass on `start_task` (clamped to the target); nothing drawn yet."""
        task = min(start_task, self.context.target_task)
        probs = [0.0] * (self.context.target_task + 1)
        probs[task] = 1.0
        return DistributionState(task_id=task, probs=probs)

    def load_state(self, data: dict[str, Any]) -> DistributionState:
        """Rebuild the state, refusing a distribution over another number of tasks."""
        state = DistributionState.model_validate(data)
        if len(state.probs) != self.context.target_task + 1:
            raise ValueError(f"probs has {len(state.probs)} tasks, expected tasks 0..target")
        return state

    def sample(self, probs: list[float], draws: int) -> int:
        """The task of draw number `draws`: inverse CDF of one seeded uniform."""
        u = np.random.default_rng([self.context.seed, draws]).random()
        cumulative = np.cumsum(probs)
        index = int(np.searchsorted(cumulative, u * cumulative[-1], side="right"))
        return min(index, len(probs) - 1)

    def decide(
        self, state: DistributionState, outcome: EpochOutcome
    ) -> Decision[DistributionState]:
        """Count the epoch, shift if a counter is full, then sample the next task."""
        p = self.params
        probs, successes, failures = list(state.probs), state.successes, state.failures
        if 0 <= outcome.task_id < len(probs) and probs[outcome.task_id] > 0:
            ok, why = judge_epoch(outcome, p.beta, self.context.cost_limit)
            successes, failures = successes + int(ok), failures + int(not ok)
        else:
            why = f"task {outcome.task_id} is outside the distribution: not counted"
        if successes >= p.successes_to_shift:
            probs, successes, failures = shifted(probs, p.shift, harder=True), 0, 0
            why = f"shifted harder after {p.successes_to_shift} successes"
        elif failures >= p.failures_to_shift:
            probs, successes, failures = shifted(probs, p.shift, harder=False), 0, 0
            why = f"shifted easier after {p.failures_to_shift} failures"
        task = self.sample(probs, state.draws)
        new = DistributionState(
            task_id=task, probs=probs, successes=successes, failures=failures, draws=state.draws + 1
        )
        counts = f"{successes}/{p.successes_to_shift} successes, {failures}/{p.failures_to_shift}"
        reason = f"sampled task {task} (mean task {mean_task(probs):.2f}); {why}; {counts} failures"
        return Decision(new, reason)

    def describe(self, state: DistributionState) -> dict[str, Any]:
        """The state plus the mean task and the mass already on the target."""
        return {
            **state.model_dump(mode="json"),
            "mean_task": mean_task(state.probs),
            "target_mass": state.probs[-1],
        }


def mean_task(probs: list[float]) -> float:
    """The expected task index: one number for how far the distribution has moved."""
    return sum(i * p for i, p in enumerate(probs))
