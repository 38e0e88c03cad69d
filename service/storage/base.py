"""The storage contract of the teacher.

- Every mutation of a run happens inside `Storage.transaction(run_id)`: the run row is
  locked for the whole block (SQLite: BEGIN IMMEDIATE; PostgreSQL: SELECT ... FOR UPDATE),
  and everything written in the block commits together or not at all. Concurrent reports
  for the same run are thereby serialised: no lost update, no double count.
- Reads return fresh copies (dataclasses built from rows); changing them changes nothing
  until saved through a transaction.
- The history is append-only: epochs, evaluations and transitions are never rewritten, so a
  progression can be recomputed from the stored summaries at any time.
"""

import abc
from collections.abc import Iterator
from contextlib import AbstractContextManager
from dataclasses import dataclass
from datetime import datetime
from typing import Any


@dataclass
class RunRecord:
    """One run and its live state (policy state, metric window, position)."""

    id: str
    name: str | None
    status: str
    status_reason: str
    spec: dict[str, Any]
    curriculum: dict[str, Any]
    policy_state: dict[str, Any]
    metrics_state: dict[str, Any]
    next_epoch: int
    current_task: int
    last_trained_task: int | None
    created_at: datetime
    updated_at: datetime
    last_report_at: datetime | None = None
    holder: str | None = None
    lease_expires_at: datetime | None = None
    heartbeat_at: datetime | None = None
    checkpoint_uri: str | None = None


@dataclass
class EpochRecord:
    """A recorded epoch: the summary as received, what the teacher computed and answered."""

    run_id: str
    epoch: int
    task_id: int
    summary: dict[str, Any]
    metrics: dict[str, Any]
    policy_state: dict[str, Any]
    assignment: dict[str, Any]
    recorded_at: datetime


@dataclass
class EvaluationRecord:
    """A recorded evaluation on the target task."""

    run_id: str
    epoch: int
    task_id: int
    summary: dict[str, Any]
    mean_return: float
    mean_cost: float
    recorded_at: datetime


@dataclass
class TransitionRecord:
    """A task, status or policy change."""

    run_id: str
    kind: str
    epoch: int
    before: str
    after: str
    reason: str
    at: datetime


class RunTransaction(abc.ABC):
    """The writes allowed on one locked run."""

    run: RunRecord

    @abc.abstractmethod
    def epoch(self, epoch: int) -> EpochRecord | None:
        """The stored epoch of this run, if any."""

    @abc.abstractmethod
    def evaluation(self, epoch: int) -> EvaluationRecord | None:
        """The stored evaluation of this run after `epoch`, if any."""

    @abc.abstractmethod
    def add_epoch(self, record: EpochRecord) -> None: ...

    @abc.abstractmethod
    def add_evaluation(self, record: EvaluationRecord) -> None: ...

    @abc.abstractmethod
    def add_transition(self, record: TransitionRecord) -> None: ...

    @abc.abstractmethod
    def save_run(self) -> None:
        """Write `self.run` back (called once, at the end of the block)."""

    @abc.abstractmethod
    def delete_run(self) -> None:
        """Delete the run and its whole history."""


class Storage(abc.ABC):
    """Durable state of all runs. Implementations must be safe to call from many threads."""

    @abc.abstractmethod
    def create_run(self, run: RunRecord, transition: TransitionRecord) -> None: ...

    @abc.abstractmethod
    def get_run(self, run_id: str) -> RunRecord | None: ...

    @abc.abstractmethod
    def list_runs(self, status: str | None = None) -> list[RunRecord]: ...

    @abc.abstractmethod
    def transaction(self, run_id: str) -> AbstractContextManager[RunTransaction | None]:
        """Lock the run for a block of writes; yields None when the run does not exist."""

    @abc.abstractmethod
    def epochs(self, run_id: str) -> Iterator[EpochRecord]:
        """The run's epochs in order."""

    @abc.abstractmethod
    def epoch_metrics(
        self, run_id: str, since_epoch: int = 0
    ) -> list[tuple[int, int, dict[str, Any]]]:
        """(epoch, task_id, metrics) from `since_epoch` on, in order: no summaries parsed."""

    @abc.abstractmethod
    def evaluations(self, run_id: str) -> list[EvaluationRecord]: ...

    @abc.abstractmethod
    def transitions(self, run_id: str) -> list[TransitionRecord]: ...

    @abc.abstractmethod
    def ping(self) -> None:
        """Raise if the store is unreachable."""

    @abc.abstractmethod
    def close(self) -> None: ...
