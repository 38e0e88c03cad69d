"""The wire format of safestep: the only definition both the teacher and trainers use.

Nothing here imports from `service` or `trainer_client`.
"""

from schemas._base import SCHEMA_VERSION, WireModel
from schemas.assignment import Assignment
from schemas.curriculum import CurriculumSpec, CurriculumSummary, TaskSpec
from schemas.epoch import EpisodeStats, EpochSummary, EvaluationAck, EvaluationSummary, LearnerStats
from schemas.errors import ErrorReply
from schemas.events import RunEvent
from schemas.layout import Circle, StartRegion, TaskLayout
from schemas.policy import (
    AdaptivePolicySpec,
    BaselinePolicySpec,
    DistributionPolicySpec,
    PolicySpec,
    StaticPolicySpec,
    ThresholdPolicySpec,
)
from schemas.progression import EvaluationPoint, Progression, ProgressionPoint, Transition
from schemas.run import RunCreate, RunPublic, RunsPublic, RunStatus, RunUpdate, TaskChangeSpec

WIRE_MODELS: dict[str, type[WireModel]] = {
    model.__name__: model
    for model in (
        RunCreate,
        RunUpdate,
        RunPublic,
        RunsPublic,
        EpochSummary,
        EvaluationSummary,
        EvaluationAck,
        Assignment,
        Progression,
        RunEvent,
        ErrorReply,
        CurriculumSpec,
    )
}
"""The models trainers in other languages need, by name (see `safestep schema export`)."""

__all__ = [
    "SCHEMA_VERSION",
    "WIRE_MODELS",
    "AdaptivePolicySpec",
    "Assignment",
    "BaselinePolicySpec",
    "Circle",
    "CurriculumSpec",
    "CurriculumSummary",
    "DistributionPolicySpec",
    "EpisodeStats",
    "EpochSummary",
    "ErrorReply",
    "EvaluationAck",
    "EvaluationPoint",
    "EvaluationSummary",
    "LearnerStats",
    "PolicySpec",
    "Progression",
    "ProgressionPoint",
    "RunCreate",
    "RunEvent",
    "RunPublic",
    "RunStatus",
    "RunUpdate",
    "RunsPublic",
    "StartRegion",
    "StaticPolicySpec",
    "TaskChangeSpec",
    "TaskLayout",
    "TaskSpec",
    "ThresholdPolicySpec",
    "Transition",
    "WireModel",
]
