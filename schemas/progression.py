"""How a run progresses through its curriculum: per-epoch metrics for dashboards."""

from datetime import datetime
from typing import Any

from pydantic import Field

from schemas._base import SCHEMA_VERSION, WireModel


class ProgressionPoint(WireModel):
    """Metrics after one epoch (moving averages over the last 100 episodes, SPEC 2)."""

    epoch: int
    task_id: int
    episodes: int = Field(description="Episodes finished in this epoch.")
    goals: int = Field(description="Episodes of this epoch that reached the goal.")
    epoch_cost: float | None = Field(description="Mean episode cost of this epoch.")
    ma_return: float | None
    ma_cost: float | None
    regret: float = Field(description="Cumulative constraint-violation regret (eq. 3.5).")
    next_task: int
    lagrange_multiplier: float | None = None
    learning_rate: float | None = None
    policy_state: dict[str, Any]
    recorded_at: datetime


class EvaluationPoint(WireModel):
    """One evaluation on the target task."""

    epoch: int
    task_id: int
    mean_return: float
    mean_cost: float
    goal_rate: float
    episodes: int
    recorded_at: datetime


class Transition(WireModel):
    """A change in the run's history: task, status, policy or lease holder."""

    kind: str = Field(description="'task', 'status', 'policy' or 'lease'.")
    epoch: int = Field(description="The next epoch when it happened.")
    before: str
    after: str
    reason: str
    at: datetime


class Progression(WireModel):
    """The whole history of a run."""

    schema_version: int = SCHEMA_VERSION
    run_id: str
    cost_limit: float
    target_task: int
    points: list[ProgressionPoint]
    evaluations: list[EvaluationPoint]
    transitions: list[Transition]
