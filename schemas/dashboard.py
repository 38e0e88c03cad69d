"""What the dashboard pages fetch: run rows, one run's downsampled history, group statistics.

These are read models for the browser, built by `service.dashboard.data` from the core's
stored per-epoch metrics. Long series arrive downsampled (`points` < `total_points`), so a
page stays fast for runs of thousands of epochs.
"""

from datetime import datetime
from typing import Any

from pydantic import Field

from schemas._base import SCHEMA_VERSION, WireModel
from schemas.run import RunPublic, RunStatus


class DashboardConfig(WireModel):
    """What a page needs to know before its first call."""

    schema_version: int = SCHEMA_VERSION
    token_required: bool = Field(description="Start, stop and swap need the API token.")
    statuses: list[RunStatus]
    policy_kinds: list[str]
    policy_defaults: dict[str, dict[str, Any]] = Field(
        description="The default spec of each policy kind, to prefill the swap form."
    )


class RunRow(WireModel):
    """One line of the runs page."""

    id: str
    name: str | None
    status: RunStatus
    status_reason: str
    curriculum: str
    policy: str = Field(description="The policy kind.")
    algorithm: str | None = Field(description="The run's `algo` label, if any.")
    labels: dict[str, str]
    seed: int
    current_task: int
    current_task_name: str
    target_task: int
    epochs_done: int
    epoch_budget: int
    ma_return: float | None
    ma_cost: float | None
    cost_limit: float
    regret: float
    last_report_at: datetime | None
    created_at: datetime
    holder: str | None = Field(default=None, description="Worker holding the run's lease.")
    heartbeat_at: datetime | None = Field(default=None, description="Its last heartbeat.")


class RunsOverview(WireModel):
    """The runs page: rows plus the values its filters can take."""

    schema_version: int = SCHEMA_VERSION
    runs: list[RunRow]
    count: int
    labels: dict[str, list[str]] = Field(description="Every label key with the values seen.")


class Series(WireModel):
    """Per-epoch training metrics on a common epoch axis, possibly downsampled."""

    epochs: list[int]
    task: list[int] = Field(description="The task trained in each epoch (a step line).")
    ma_return: list[float | None]
    ma_cost: list[float | None]
    regret: list[float]
    total_points: int = Field(description="Epochs before downsampling.")


class EvaluationSeries(WireModel):
    """Evaluations on the target task after the given epochs."""

    epochs: list[int]
    mean_return: list[float]
    mean_cost: list[float]
    goal_rate: list[float]
    total_points: int


class TaskChange(WireModel):
    """The run moved from one task to another; `epoch` is the first epoch on `after`."""

    epoch: int
    before: int
    after: int
    reason: str


class Competence(WireModel):
    """How far the policy thinks the agent is, as the policy itself describes it."""

    policy: str
    task_id: int = Field(description="The task of the next epoch.")
    distribution: list[float] = Field(
        description="Probability of each task for the next epoch (a Dirac for most policies)."
    )
    successes: int | None = Field(default=None, description="Successful epochs counted so far.")
    needed: int | None = Field(default=None, description="Successes needed to advance (kappa).")
    epochs_on_task: int | None = None
    summary: str = Field(description="One line for humans, e.g. '12/20 successful epochs'.")
    state: dict[str, Any] = Field(description="The policy's own description of its state.")


class TaskCard(WireModel):
    """One task of the run's curriculum, with the address of its picture."""

    id: int
    name: str
    description: str
    has_layout: bool
    picture: str | None = Field(description="URL of the task's SVG, when it has a layout.")
    hazards: int
    is_target: bool


class RunView(WireModel):
    """Everything the run page draws."""

    schema_version: int = SCHEMA_VERSION
    run: RunPublic
    cost_limit: float
    series: Series
    evaluations: EvaluationSeries
    task_changes: list[TaskChange]
    task_changes_truncated: bool = Field(
        description="Too many changes to draw as lines (a policy that samples every epoch)."
    )
    competence: Competence = Field(description="The policy's current state.")
    tasks: list[TaskCard]


class Band(WireModel):
    """Mean and standard error over the runs of a group, per epoch of `CompareGroup.epochs`."""

    mean: list[float | None]
    stderr: list[float | None] = Field(description="None where fewer than two runs count.")


class SeedProgression(WireModel):
    """One run's task over epochs, drawn as a transparent step line."""

    run_id: str
    name: str | None
    seed: int
    epochs: list[int]
    task: list[int]


class Final(WireModel):
    """Mean and standard error of a metric's last value over the runs of a group."""

    mean: float | None
    stderr: float | None
    n: int


class CompareGroup(WireModel):
    """Runs that share a group value, e.g. all seeds of the adaptive curriculum."""

    key: str
    run_ids: list[str]
    epochs: list[int]
    runs_counted: list[int] = Field(description="How many runs reached each epoch.")
    ma_return: Band
    ma_cost: Band
    regret: Band
    task_changes: list[int] = Field(description="Epochs where every run of the group changed.")
    progressions: list[SeedProgression]
    final_return: Final
    final_cost: Final
    final_regret: Final
    final_eval_return: Final
    final_eval_cost: Final


class CompareView(WireModel):
    """The compare page: one entry per group."""

    schema_version: int = SCHEMA_VERSION
    group_by: str
    cost_limit: float | None = Field(description="Shared by all runs; None when they differ.")
    groups: list[CompareGroup]
    total_points: int = Field(description="Epochs of the longest run before downsampling.")
