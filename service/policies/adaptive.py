"""Adaptive curriculum, basic instantiation (thesis 5.2.1, Algorithm 1).

A Dirac distribution on the current task. An epoch is *successful* when at least one
episode reached the goal and the epoch's expected (mean episode) cost is <= beta * alpha
(Algorithm 1, line 10). After kappa successful epochs the Dirac moves to the next task
and the counter resets (lines 13-15).

The successes need not be consecutive: Algorithm 1 only increments the counter on a
success (line 11) and resets it only after a task change (line 15); an unsuccessful epoch
leaves it unchanged. So kappa counts successes on the task, not a streak. At the target
there is no next task; the counter keeps counting, so a dashboard still shows competence.
"""

from typing import Any, ClassVar

from pydantic import Field

from schemas.policy import AdaptivePolicySpec
from service.policies.base import BasePolicy, Decision, EpochOutcome, PolicyState


def judge_epoch(outcome: EpochOutcome, beta: float, cost_limit: float) -> tuple[bool, str]:
    """Whether an epoch was successful (Algorithm 1, line 10), with the reason if not.

    An epoch without a finished episode (mean_cost None) has no expected cost to compare,
    so it is not successful.
    """
    if outcome.mean_cost is None:
        return False, "no finished episode"
    if outcome.goals < 1:
        return False, "no goal reached"
    bound = beta * cost_limit
    if outcome.mean_cost > bound:
        return False, f"mean cost {outcome.mean_cost:.3g} > {bound:.3g}"
    return True, f"goal reached with mean cost {outcome.mean_cost:.3g} <= {bound:.3g}"


class AdaptiveState(PolicyState):
    """The current task and how far the agent is towards leaving it."""

    successes: int = Field(default=0, ge=0, description="Successful epochs on the current task.")
    epochs_on_task: int = Field(default=0, ge=0, description="Epochs counted on the current task.")


class AdaptivePolicy(BasePolicy[AdaptivePolicySpec, AdaptiveState]):
    """Advance one task after kappa successful epochs on it; stay at the target.

    An epoch that ran another task than the current one (the trainer was still on the
    previous policy's task after a swap) says nothing about competence on the current
    task, so it is not counted.
    """

    State: ClassVar[type[PolicyState]] = AdaptiveState

    def initial_state(self, start_task: int, start_epoch: int) -> AdaptiveState:
        """A Dirac on `start_task` (clamped to the target), with no successes yet."""
        return AdaptiveState(task_id=min(start_task, self.context.target_task))

    def decide(self, state: AdaptiveState, outcome: EpochOutcome) -> Decision[AdaptiveState]:
        """Count the epoch if successful; advance once kappa successes are reached."""
        task, kappa, target = state.task_id, self.params.kappa, self.context.target_task
        if outcome.task_id != task:
            reason = f"epoch {outcome.epoch} ran task {outcome.task_id}, not {task}: not counted"
            return Decision(state.model_copy(), reason)
        ok, why = judge_epoch(outcome, self.params.beta, self.context.cost_limit)
        successes = state.successes + int(ok)
        epochs = state.epochs_on_task + 1
        if successes >= kappa and task < target:
            new = AdaptiveState(task_id=task + 1)
            return Decision(new, f"advanced to task {task + 1} after {successes} successful epochs")
        new = AdaptiveState(task_id=task, successes=successes, epochs_on_task=epochs)
        label = f"target task {task}" if task == target else f"task {task}"
        return Decision(new, f"{successes}/{kappa} successful epochs on {label} ({why})")

    def describe(self, state: AdaptiveState) -> dict[str, Any]:
        """The state plus kappa and beta, for a "successes vs kappa" display."""
        return {
            **state.model_dump(mode="json"),
            "kappa": self.params.kappa,
            "beta": self.params.beta,
            "at_target": state.task_id >= self.context.target_task,
        }
