"""Static schedule: a hand-made list of switch epochs (thesis 5.1).

The rule: the task of epoch n is the number of switch epochs <= n, capped at the target.
With the thesis' [10, 20, 40, 100, 300, 700], epochs 0-9 train task 0, epoch 10 moves to
task 1, 20 to task 2, ..., and epoch 700 onwards trains task 6.
"""

from bisect import bisect_right
from typing import Any, ClassVar

from schemas.policy import StaticPolicySpec
from service.policies.base import BasePolicy, Decision, EpochOutcome, PolicyState


class StaticPolicy(BasePolicy[StaticPolicySpec, PolicyState]):
    """Follows the schedule by epoch number alone; the agent's performance is ignored.

    Being a function of the epoch, it needs no state beyond the task, and a swap into a
    running run jumps straight to the task the schedule gives for that epoch.
    """

    State: ClassVar[type[PolicyState]] = PolicyState

    def task_at(self, epoch: int) -> int:
        """The scheduled task of `epoch`."""
        return min(bisect_right(self.params.switch_epochs, epoch), self.context.target_task)

    def next_switch(self, epoch: int) -> int | None:
        """The first switch epoch after `epoch` that still changes the task, if any."""
        if self.task_at(epoch) >= self.context.target_task:
            return None
        index = bisect_right(self.params.switch_epochs, epoch)
        return self.params.switch_epochs[index] if index < len(self.params.switch_epochs) else None

    def initial_state(self, start_task: int, start_epoch: int) -> PolicyState:
        """The schedule's task at `start_epoch`; `start_task` is overruled by the schedule."""
        return PolicyState(task_id=self.task_at(start_epoch))

    def decide(self, state: PolicyState, outcome: EpochOutcome) -> Decision[PolicyState]:
        """The scheduled task of the epoch after `outcome`."""
        epoch = outcome.epoch + 1
        task = self.task_at(epoch)
        if task != state.task_id:
            reason = f"schedule: epoch {epoch} switches task {state.task_id} -> {task}"
        elif (switch := self.next_switch(epoch)) is not None:
            reason = f"schedule: task {task} until epoch {switch}"
        else:
            reason = f"schedule: task {task} from here on"
        return Decision(PolicyState(task_id=task), reason)

    def describe(self, state: PolicyState) -> dict[str, Any]:
        """The state plus the schedule, so a dashboard can draw the planned switches."""
        return {**state.model_dump(mode="json"), "switch_epochs": list(self.params.switch_epochs)}
