"""Run events: what the teacher publishes for dashboards and tools to follow."""

from datetime import datetime
from typing import Any, Literal

from schemas._base import SCHEMA_VERSION, WireModel

EventKind = Literal[
    "created", "status", "task", "policy", "epoch", "evaluation", "deleted", "lease"
]


class RunEvent(WireModel):
    """One thing that happened to a run, published after it was stored."""

    schema_version: int = SCHEMA_VERSION
    kind: EventKind
    run_id: str
    epoch: int
    at: datetime
    data: dict[str, Any]
