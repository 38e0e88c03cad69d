"""Runs: what a user creates, and what the teacher tells about it."""

from datetime import datetime
from enum import StrEnum

from pydantic import Field

from schemas._base import WireModel
from schemas.policy import AdaptivePolicySpec, PolicySpec

Labels = dict[str, str]


def parse_labels(items: list[str]) -> Labels:
    """`key=value` strings (a query parameter, a CLI option) as labels; ValueError if not."""
    labels = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"label {item!r} is not key=value")
        labels[key] = value
    return labels


class RunStatus(StrEnum):
    """Lifecycle: created -> running <-> stopped; running -> finished | failed."""

    CREATED = "created"
    RUNNING = "running"
    STOPPED = "stopped"
    FINISHED = "finished"
    FAILED = "failed"


class TaskChangeSpec(WireModel):
    """What the learner does when the task changes (thesis 6.3.4-6.3.5; defaults = best)."""

    reset_lr: bool = Field(default=True, description="Restart the learning-rate decay.")
    keep_multiplier: bool = Field(default=True, description="Keep the Lagrange multiplier.")


class RunCreate(WireModel):
    """A new run: a curriculum, a policy and the training budget."""

    name: str | None = Field(default=None, max_length=200)
    curriculum: str = Field(default="main", min_length=1, max_length=100)
    target_task: int | None = Field(
        default=None, ge=0, description="Cut the curriculum at this task (default: its target)."
    )
    policy: PolicySpec = Field(default_factory=AdaptivePolicySpec)
    cost_limit: float = Field(default=5.0, ge=0, le=1e9, description="alpha, per-episode cost.")
    epoch_budget: int = Field(default=500, ge=1, le=10_000_000)
    steps_per_epoch: int = Field(default=1000, ge=1, le=10_000_000)
    seed: int = Field(default=0, ge=0, le=2**32 - 1)
    eval_every: int = Field(default=10, ge=0, le=1_000_000, description="0 turns evaluation off.")
    eval_episodes: int = Field(default=5, ge=0, le=10_000)
    on_task_change: TaskChangeSpec = Field(default_factory=TaskChangeSpec)
    labels: Labels = Field(default_factory=dict, description="Free-form, e.g. algo=PPOLag.")


class RunUpdate(WireModel):
    """Fields of a run a user may edit at any time."""

    name: str | None = Field(default=None, max_length=200)
    labels: Labels | None = None


class RunPublic(WireModel):
    """A run as the API shows it."""

    schema_version: int
    id: str
    name: str | None
    status: RunStatus
    spec: RunCreate
    curriculum_tasks: list[str] = Field(description="Task names, index = task id.")
    target_task: int
    current_task: int
    next_epoch: int = Field(description="Epochs recorded so far = index of the next epoch.")
    ma_return: float | None
    ma_cost: float | None
    regret: float
    episodes: int
    status_reason: str
    created_at: datetime
    updated_at: datetime
    last_report_at: datetime | None
    holder: str | None = Field(default=None, description="Worker holding the run's lease.")
    lease_expires_at: datetime | None = None
    heartbeat_at: datetime | None = None
    checkpoint_uri: str | None = Field(default=None, description="Last holder's checkpoint.")


class RunsPublic(WireModel):
    """A page of runs."""

    runs: list[RunPublic]
    count: int
