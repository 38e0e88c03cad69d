"""The lease rules: a started run is trained by at most one worker at a time.

Pure functions on a locked `RunRecord` (the core calls them inside its transactions):
who may claim a run, who may report for it, and how a lease is taken, renewed and given
back. A worker silent past its lease is presumed dead; the run may then be claimed by
another, and the old holder's late reports are refused, never counted.
"""

from datetime import datetime, timedelta

from schemas import RunStatus
from schemas.lease import ClaimRequest, WorkerPublic
from service.errors import LeaseLost
from service.storage import RunRecord

DEFAULT_ALGO = "PPOLag"
"""The algorithm of a run without an `algo` label (the trainer's default too)."""


def claimable(run: RunRecord, request: ClaimRequest, now: datetime) -> bool:
    """Running, held by nobody alive (or by the asker), and of an algorithm it trains."""
    if run.status != RunStatus.RUNNING:
        return False
    free = (
        run.holder is None
        or run.holder == request.worker
        or run.lease_expires_at is None
        or run.lease_expires_at <= now
    )
    algo = run.spec["labels"].get("algo", DEFAULT_ALGO)
    return free and (request.algos is None or algo in request.algos)


def take(run: RunRecord, worker: str, now: datetime, lease: timedelta) -> str:
    """Make `worker` the holder; returns why (for the run's history)."""
    reason = "claimed" if run.holder is None else f"lease of {run.holder} expired"
    run.holder, run.lease_expires_at, run.heartbeat_at = worker, now + lease, now
    return reason


def renew(run: RunRecord, now: datetime, lease: timedelta) -> None:
    run.lease_expires_at, run.heartbeat_at = now + lease, now


def release(run: RunRecord) -> None:
    run.holder = run.lease_expires_at = None


def require_holder(run: RunRecord, worker: str) -> None:
    """Heartbeats and releases come from the holder only."""
    if run.holder != worker:
        raise LeaseLost(_lost(run, worker))


def check_reporter(run: RunRecord, worker: str | None) -> None:
    """A leased run takes reports from its holder only; an unleased run from anyone."""
    if run.holder is not None and worker != run.holder:
        raise LeaseLost(_lost(run, worker))


def _lost(run: RunRecord, worker: str | None) -> str:
    holder = f"held by {run.holder}" if run.holder else f"not held ({run.status})"
    return f"run {run.id} is {holder}, not by {worker}: this worker's lease was lost"


def workers(runs: list[RunRecord], now: datetime) -> list[WorkerPublic]:
    """Every worker holding one of `runs`, with its last heartbeat."""
    held: dict[str, list[RunRecord]] = {}
    for run in runs:
        if run.holder is not None:
            held.setdefault(run.holder, []).append(run)
    return [
        WorkerPublic(
            worker=worker,
            runs=[run.id for run in mine],
            last_heartbeat=max((r.heartbeat_at for r in mine if r.heartbeat_at), default=None),
            alive=any(r.lease_expires_at is not None and r.lease_expires_at > now for r in mine),
        )
        for worker, mine in sorted(held.items())
    ]
