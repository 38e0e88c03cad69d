"""The `Teacher` interface trainers talk to; REST and Zenoh implement it.

Reporting is idempotent at the teacher (the same (run, epoch) summary is counted once and
answered with the same assignment), so every call here may be retried after a lost
connection without double counting.
"""

from typing import Protocol

from schemas import (
    Assignment,
    CurriculumSpec,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    RunPublic,
)
from schemas.lease import ClaimReply, ClaimRequest, Heartbeat, LeaseGrant


class TeacherError(Exception):
    """The teacher refused a request (4xx or a Zenoh error reply): retrying will not help."""

    def __init__(self, status: int, code: str, detail: str) -> None:
        super().__init__(f"{status} {code}: {detail}")
        self.status = status
        self.code = code
        self.detail = detail


class TeacherUnavailable(Exception):
    """The teacher could not be reached within the retry budget."""


class Teacher(Protocol):
    """What a trainer needs from the teacher."""

    def run(self, run_id: str) -> RunPublic:
        """The run's spec and status."""
        ...

    def curriculum(self, run_id: str) -> CurriculumSpec:
        """The run's curriculum with its task layouts (cut at the run's target)."""
        ...

    def assignment(self, run_id: str) -> Assignment:
        """The task to train next (the first call of a fresh or resumed trainer)."""
        ...

    def report(self, summary: EpochSummary) -> Assignment:
        """Record an epoch; the answer says what to train next (or to stop)."""
        ...

    def evaluate(self, summary: EvaluationSummary) -> EvaluationAck:
        """Record an evaluation on the target task."""
        ...

    def claim(self, request: ClaimRequest) -> ClaimReply:
        """A started run nobody holds, leased to `request.worker` (or no grant)."""
        ...

    def heartbeat(self, beat: Heartbeat) -> LeaseGrant:
        """Renew the lease; raises TeacherError 409 lease_lost when it is gone."""
        ...

    def release(self, beat: Heartbeat) -> RunPublic:
        """Give the run back."""
        ...

    def close(self) -> None:
        """Release connections."""
        ...
