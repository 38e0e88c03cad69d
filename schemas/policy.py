"""Curriculum policy specs: a discriminated union by `kind`.

Each spec holds the hyper-parameters of one policy in `service/policies/`.
"""

import itertools
from typing import Annotated, Literal

from pydantic import Field, field_validator

from schemas._base import WireModel

THESIS_SWITCH_EPOCHS = [10, 20, 40, 100, 300, 700]


class BaselinePolicySpec(WireModel):
    """No curriculum: always the target task."""

    kind: Literal["baseline"] = "baseline"


class StaticPolicySpec(WireModel):
    """A fixed schedule: move one task up at each switch epoch (thesis 5.1)."""

    kind: Literal["static"] = "static"
    switch_epochs: list[int] = Field(
        default_factory=lambda: list(THESIS_SWITCH_EPOCHS),
        max_length=1000,
        description="Epoch i of this list is when the run moves from task i to task i+1.",
    )

    @field_validator("switch_epochs")
    @classmethod
    def _increasing(cls, epochs: list[int]) -> list[int]:
        if any(e < 1 for e in epochs) or any(a >= b for a, b in itertools.pairwise(epochs)):
            raise ValueError("switch_epochs must be positive and strictly increasing")
        return epochs


class AdaptivePolicySpec(WireModel):
    """Algorithm 1 (thesis 5.2.1): advance after kappa successful epochs."""

    kind: Literal["adaptive"] = "adaptive"
    beta: float = Field(
        default=1.0, gt=0, le=100, description="Success needs mean cost <= beta*alpha."
    )
    kappa: int = Field(default=20, ge=1, le=100_000, description="Successful epochs to advance.")


class DistributionPolicySpec(WireModel):
    """Distribution shifting (Wu and Tian): a categorical over tasks, sampled every epoch."""

    kind: Literal["distribution"] = "distribution"
    beta: float = Field(
        default=1.0, gt=0, le=100, description="Success needs mean cost <= beta*alpha."
    )
    successes_to_shift: int = Field(
        default=5, ge=1, le=100_000, description="Successful epochs before mass moves harder."
    )
    failures_to_shift: int = Field(
        default=10, ge=1, le=100_000, description="Failed epochs before mass moves easier."
    )
    shift: float = Field(default=0.2, gt=0, le=1, description="Share of mass moved per shift.")


class ThresholdPolicySpec(WireModel):
    """Metric threshold (Asada): advance once a metric has converged and the task is safe."""

    kind: Literal["threshold"] = "threshold"
    metric: Literal["ma_return", "ma_cost", "value_estimate"] = Field(
        default="ma_return",
        description="ma_* are computed by the teacher; value_estimate comes from learner stats.",
    )
    threshold: float = Field(default=0.05, gt=0, description="Converged when |delta| < threshold.")
    window: int = Field(
        default=10,
        ge=1,
        le=10_000,
        description="Converged when the metric's range over the last window+1 epochs < threshold.",
    )
    beta: float = Field(default=1.0, gt=0, le=100, description="Also needs MA cost <= beta*alpha.")
    min_epochs: int = Field(default=10, ge=1, le=100_000, description="Epochs on a task first.")


PolicySpec = Annotated[
    BaselinePolicySpec
    | StaticPolicySpec
    | AdaptivePolicySpec
    | DistributionPolicySpec
    | ThresholdPolicySpec,
    Field(discriminator="kind"),
]
"""Any policy spec; `kind` picks the policy."""

POLICY_KINDS = ["baseline", "static", "adaptive", "distribution", "threshold"]
