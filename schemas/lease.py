"""Worker leases: a started run is trained by at most one worker at a time.

A worker claims a run, renews its lease with heartbeats (every epoch report renews it
too), and releases it when done. A worker that dies lets its lease expire; the run goes
back to the queue and the next worker resumes it from the recorded checkpoint location.
"""

from datetime import datetime

from pydantic import Field

from schemas._base import SCHEMA_VERSION, WireModel
from schemas.run import RunPublic

WorkerId = str


class ClaimRequest(WireModel):
    """An idle worker asks for a started run to train."""

    schema_version: int = SCHEMA_VERSION
    worker: WorkerId = Field(min_length=1, max_length=200, description="Unique per slot.")
    algos: list[str] | None = Field(
        default=None, max_length=100, description="Only runs whose algo label is one of these."
    )


class Heartbeat(WireModel):
    """The holder is alive; optionally where its checkpoint of the run lives."""

    schema_version: int = SCHEMA_VERSION
    run_id: str = Field(min_length=1, max_length=64)
    worker: WorkerId = Field(min_length=1, max_length=200)
    checkpoint_uri: str | None = Field(default=None, max_length=2000)


class LeaseGrant(WireModel):
    """The run is the worker's until `expires_at`, renewed by heartbeats and reports."""

    schema_version: int = SCHEMA_VERSION
    run: RunPublic
    worker: WorkerId
    expires_at: datetime
    lease_seconds: float
    checkpoint_uri: str | None = Field(description="Where the last holder's checkpoint is.")


class ClaimReply(WireModel):
    """A grant, or None when no started run is free."""

    schema_version: int = SCHEMA_VERSION
    grant: LeaseGrant | None


class WorkerPublic(WireModel):
    """A worker as seen by the teacher: the runs it holds and its last heartbeat."""

    worker: WorkerId
    runs: list[str]
    last_heartbeat: datetime | None
    alive: bool = Field(description="At least one of its leases has not expired.")
