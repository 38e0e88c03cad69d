"""What a trainer reports: epoch summaries and evaluations."""

from pydantic import Field

from schemas._base import SCHEMA_VERSION, WireModel

MAX_EPISODES_PER_SUMMARY = 100_000


class EpisodeStats(WireModel):
    """One finished episode (episodes cut at the epoch end are not reported)."""

    ret: float = Field(ge=-1e9, le=1e9, description="Undiscounted return.")
    cost: float = Field(ge=0, le=1e9, description="Cumulative cost.")
    length: int = Field(ge=1, le=10_000_000)
    goal_reached: bool


class LearnerStats(WireModel):
    """Optional learner state, kept for plots and for metric-based policies."""

    lagrange_multiplier: float | None = Field(default=None, ge=0)
    learning_rate: float | None = Field(default=None, ge=0)
    value_estimate: float | None = None
    extra: dict[str, float] = Field(default_factory=dict, max_length=100)


class EpochSummary(WireModel):
    """One epoch of training, as reported after it (idempotent per run and epoch)."""

    schema_version: int = SCHEMA_VERSION
    run_id: str = Field(min_length=1, max_length=64)
    epoch: int = Field(ge=0)
    task_id: int = Field(ge=0)
    env_steps: int = Field(ge=0, le=100_000_000)
    episodes: list[EpisodeStats] = Field(max_length=MAX_EPISODES_PER_SUMMARY)
    learner: LearnerStats | None = None
    worker: str | None = Field(default=None, max_length=200)


class EvaluationSummary(WireModel):
    """Deterministic episodes on the run's target task, after epoch `epoch`."""

    schema_version: int = SCHEMA_VERSION
    run_id: str = Field(min_length=1, max_length=64)
    epoch: int = Field(ge=0)
    task_id: int = Field(ge=0)
    episodes: list[EpisodeStats] = Field(min_length=1, max_length=10_000)


class EvaluationAck(WireModel):
    """The teacher's receipt for an evaluation."""

    schema_version: int = SCHEMA_VERSION
    run_id: str
    epoch: int
    mean_return: float
    mean_cost: float
    duplicate: bool = Field(description="True when this evaluation was already recorded.")
