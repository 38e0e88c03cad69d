"""Shared builders for policy tests: a thesis-sized context and epoch outcomes.

A plain module (not conftest.py) so tests can import it: pytest's prepend import mode puts
this directory on sys.path. The name is unique so it cannot shadow another test helper.
"""

from collections.abc import Callable
from typing import Any

from schemas.epoch import LearnerStats
from service.policies.base import BasePolicy, CurriculumContext, Decision, EpochOutcome

THESIS = CurriculumContext(num_tasks=7, target_task=6, cost_limit=5.0, seed=1234)
"""Seven tasks, target task 6, alpha = 5 (SPEC 2, 4)."""

OutcomeFn = Callable[[int, int], EpochOutcome]


def build_outcome(
    epoch: int,
    task_id: int,
    *,
    goals: int = 1,
    mean_cost: float | None = 0.0,
    episodes: int | None = None,
    mean_return: float | None = 1.0,
    ma_return: float | None = None,
    ma_cost: float | None = None,
    value_estimate: float | None = None,
    regret: float = 0.0,
) -> EpochOutcome:
    """One epoch; by default a successful one (a goal reached at zero cost)."""
    if episodes is None:
        episodes = 0 if mean_cost is None else max(goals, 1)
    learner = None if value_estimate is None else LearnerStats(value_estimate=value_estimate)
    return EpochOutcome(
        epoch=epoch,
        task_id=task_id,
        episodes=episodes,
        goals=goals,
        mean_cost=mean_cost,
        mean_return=mean_return if episodes else None,
        ma_return=ma_return,
        ma_cost=ma_cost,
        regret=regret,
        learner=learner,
    )


def run_epochs(
    policy: BasePolicy[Any, Any],
    state: Any,
    epochs: range,
    make: OutcomeFn = build_outcome,
) -> list[Decision[Any]]:
    """Drive `policy` like the teacher: each epoch trains the task the last decision chose."""
    decisions = []
    for epoch in epochs:
        decision = policy.decide(state, make(epoch, state.task_id))
        decisions.append(decision)
        state = decision.state
    return decisions


def tasks(first_task: int, decisions: list[Decision[Any]]) -> list[int]:
    """The task trained in each epoch: the first one, then what each decision chose."""
    return [first_task] + [d.state.task_id for d in decisions]
