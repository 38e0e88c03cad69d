"""Metric threshold (Asada et al. [1996]; thesis 4.2.3 and 5.2, SPEC 6).

Asada et al. move to the next set of states once the agent has converged: the change of
its Q-value falls under a threshold. Here the metric is `params.metric` (the teacher's MA
return or MA cost, or the learner's value estimate) and it has converged when, after at
least `min_epochs` on the task, every pair of its last `window + 1` values differs by less
than `threshold`. That includes |m_t - m_(t-window)|, and it keeps a noisy metric, whose
end points can meet by chance, from passing. As in Algorithm 1, the task must also be
safe: MA cost <= beta * alpha. A missing value (None) is neither converged nor safe.
"""

from typing import Any, ClassVar

from pydantic import Field

from schemas.policy import ThresholdPolicySpec
from service.policies.base import BasePolicy, Decision, EpochOutcome, PolicyState


class ThresholdState(PolicyState):
    """The current task and the metric's recent history on it."""

    epochs_on_task: int = Field(default=0, ge=0, description="Epochs counted on the current task.")
    history: list[float | None] = Field(
        default_factory=list, description="The metric's last window+1 values on this task."
    )


class ThresholdPolicy(BasePolicy[ThresholdPolicySpec, ThresholdState]):
    """Advance one task once the metric has converged on a safe task; stay at the target.

    Epochs that ran another task than the current one (after a swap) are not counted.
    """

    State: ClassVar[type[PolicyState]] = ThresholdState

    def initial_state(self, start_task: int, start_epoch: int) -> ThresholdState:
        """`start_task` (clamped to the target) with an empty history."""
        return ThresholdState(task_id=min(start_task, self.context.target_task))

    def metric(self, outcome: EpochOutcome) -> float | None:
        """The value of the configured metric in this epoch, if known."""
        if self.params.metric == "value_estimate":
            return outcome.learner.value_estimate if outcome.learner else None
        return getattr(outcome, self.params.metric)

    def spread(self, history: list[float | None]) -> float | None:
        """Largest difference within a full window, or None while it is not comparable."""
        if len(history) < self.params.window + 1 or any(v is None for v in history):
            return None
        values = [v for v in history if v is not None]
        return max(values) - min(values)

    def decide(self, state: ThresholdState, outcome: EpochOutcome) -> Decision[ThresholdState]:
        """Add the epoch's metric to the history; advance if converged and safe."""
        p, task, target = self.params, state.task_id, self.context.target_task
        if outcome.task_id != task:
            reason = f"epoch {outcome.epoch} ran task {outcome.task_id}, not {task}: not counted"
            return Decision(state.model_copy(deep=True), reason)
        history = [*state.history, self.metric(outcome)][-(p.window + 1) :]
        epochs = state.epochs_on_task + 1
        spread = self.spread(history)
        bound = p.beta * self.context.cost_limit
        safe = outcome.ma_cost is not None and outcome.ma_cost <= bound
        converged = epochs >= p.min_epochs and spread is not None and spread < p.threshold
        if converged and safe and task < target:
            reason = f"advanced to task {task + 1}: {p.metric} moved {spread:.3g} < {p.threshold:g}"
            return Decision(ThresholdState(task_id=task + 1), reason)
        new = ThresholdState(task_id=task, epochs_on_task=epochs, history=history)
        if task == target:
            why = "at the target task"
        elif epochs < p.min_epochs:
            why = f"{epochs}/{p.min_epochs} epochs"
        elif len(history) <= p.window:
            why = f"{len(history)}/{p.window + 1} values of {p.metric}"
        elif spread is None:
            why = f"{p.metric} missing in the last {p.window + 1} epochs"
        elif not converged:
            why = f"{p.metric} moved {spread:.3g} >= {p.threshold:g}"
        else:
            cost = "unknown" if outcome.ma_cost is None else f"{outcome.ma_cost:.3g}"
            why = f"converged but unsafe: MA cost {cost} > {bound:.3g}"
        return Decision(new, f"task {task}: {why}")

    def describe(self, state: ThresholdState) -> dict[str, Any]:
        """The state plus the current spread against the threshold."""
        return {
            **state.model_dump(mode="json"),
            "metric": self.params.metric,
            "spread": self.spread(state.history),
            "threshold": self.params.threshold,
        }
