"""The contract every curriculum policy keeps.

A policy is pure: it maps (its state, what happened in an epoch) to (its new state, the
next task). No I/O, no clock, no global RNG: randomness comes from a seed held in its
state. The teacher persists `Decision.state` after every decision, so a restarted teacher
continues exactly. Params are the policy's spec model from `schemas.policy`.
"""

import abc
from dataclasses import dataclass, field
from typing import Any, ClassVar, Generic, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from schemas.epoch import LearnerStats


class PolicyState(BaseModel):
    """The part of every policy's state the teacher reads: the task to train next."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    task_id: int = Field(ge=0, description="Task of the next epoch.")


@dataclass(frozen=True)
class CurriculumContext:
    """What a policy knows about its run; fixed for the policy's lifetime."""

    num_tasks: int
    target_task: int
    cost_limit: float
    seed: int


@dataclass(frozen=True)
class EpochOutcome:
    """One recorded epoch, with the metrics the teacher computed for it (SPEC 2)."""

    epoch: int
    task_id: int
    episodes: int
    goals: int
    mean_cost: float | None
    """Mean episode cost of this epoch: the thesis' "expected cost"; None without episodes."""
    mean_return: float | None
    ma_return: float | None
    """Moving average over the last 100 episodes of the run, across tasks."""
    ma_cost: float | None
    regret: float
    learner: LearnerStats | None = None
    extra: dict[str, Any] = field(default_factory=dict)


ParamsT = TypeVar("ParamsT", bound=BaseModel)
StateT = TypeVar("StateT", bound=PolicyState)


@dataclass(frozen=True)
class Decision(Generic[StateT]):
    """The policy's answer: its new state (whose task_id is the next task) and why."""

    state: StateT
    reason: str


class BasePolicy(abc.ABC, Generic[ParamsT, StateT]):
    """A curriculum policy. Subclasses set `State` and implement `initial_state`, `decide`.

    Args:
        params: the policy's spec (hyper-parameters), validated.
        context: the run's curriculum size, target task, cost limit and seed.
    """

    State: ClassVar[type[PolicyState]]

    def __init__(self, params: ParamsT, context: CurriculumContext) -> None:
        self.params = params
        self.context = context

    @abc.abstractmethod
    def initial_state(self, start_task: int, start_epoch: int) -> StateT:
        """The state at creation (0, 0) or when swapped in mid-run at the run's position."""

    @abc.abstractmethod
    def decide(self, state: StateT, outcome: EpochOutcome) -> Decision[StateT]:
        """The next task after the epoch `outcome`. Must not mutate `state`."""

    def load_state(self, data: dict[str, Any]) -> StateT:
        """Rebuild the state from its stored JSON form."""
        return self.State.model_validate(data)  # type: ignore[return-value]

    def describe(self, state: StateT) -> dict[str, Any]:
        """The competence state for dashboards; by default the whole state."""
        return state.model_dump(mode="json")
