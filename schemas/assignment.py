"""What the teacher answers: the next task and what to do on a change."""

from pydantic import Field

from schemas._base import SCHEMA_VERSION, WireModel
from schemas.run import RunStatus


class Assignment(WireModel):
    """Train epoch `epoch` on task `task_id` (or stop)."""

    schema_version: int = SCHEMA_VERSION
    run_id: str
    epoch: int = Field(ge=0, description="Index of the epoch to train next.")
    task_id: int = Field(ge=0)
    task_changed: bool = Field(description="Differs from the task of the previous epoch.")
    reset_lr: bool = Field(description="On a change: restart the learning-rate schedule.")
    keep_multiplier: bool = Field(description="On a change: keep the Lagrange multiplier.")
    stop: bool = Field(description="Stop training: the run is stopped, finished or failed.")
    status: RunStatus
    reason: str = Field(description="Why this task (or why stop), for humans.")
    evaluate: bool = Field(default=False, description="Evaluate on the target task first.")
