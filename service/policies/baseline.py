"""Baseline: no curriculum, every epoch trains on the target task (thesis 6.1, SPEC 6)."""

from typing import ClassVar

from schemas.policy import BaselinePolicySpec
from service.policies.base import BasePolicy, Decision, EpochOutcome, PolicyState


class BaselinePolicy(BasePolicy[BaselinePolicySpec, PolicyState]):
    """Always the target task, from the first epoch on.

    The reference every curriculum is compared against (thesis Table 6.2): the agent
    faces the hard task directly, so its early cost spike is what a curriculum dampens.
    """

    State: ClassVar[type[PolicyState]] = PolicyState

    def initial_state(self, start_task: int, start_epoch: int) -> PolicyState:
        """The target task, whatever the run did before: swapping in means "no curriculum"."""
        return PolicyState(task_id=self.context.target_task)

    def decide(self, state: PolicyState, outcome: EpochOutcome) -> Decision[PolicyState]:
        """The target task again."""
        target = self.context.target_task
        return Decision(PolicyState(task_id=target), f"baseline: always the target task {target}")
