"""The trainer loop: assignment -> train one epoch -> checkpoint -> report -> assignment.

Exactly-once reporting across crashes: the checkpoint written after an epoch holds the
learner AND that epoch's summary. A restarted trainer reloads it and re-sends the summary;
the teacher either records it now or recognises it as already recorded (idempotent), and
the loop carries on from the teacher's answer. No epoch is lost or counted twice.
"""

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from schemas import (
    Assignment,
    EpisodeStats,
    EpochSummary,
    EvaluationSummary,
    LearnerStats,
    RunPublic,
)
from trainer_client.teacher import Teacher

log = logging.getLogger(__name__)


class Learner(Protocol):
    """What the loop drives: the OmniSafe learner, or a scripted one for tests and load."""

    current_task: int | None
    """The task the learner is set up for (None before the first epoch)."""

    def switch_task(self, task_id: int, reset_lr: bool, keep_multiplier: bool) -> None: ...

    def train_epoch(self, task_id: int) -> tuple[list[EpisodeStats], LearnerStats | None]: ...

    def evaluate(self, task_id: int, episodes: int) -> list[EpisodeStats]: ...

    def save_checkpoint(self, directory: Path, extra: dict[str, Any]) -> None:
        """Atomically save everything a resume needs, plus `extra` (the pending summary)."""
        ...

    def load_checkpoint(self, directory: Path) -> dict[str, Any] | None:
        """Restore the last checkpoint and return its `extra`; None when there is none."""
        ...


EpochCallback = Callable[[EpochSummary, Assignment], None]


class ResumeMismatch(RuntimeError):
    """The checkpoint does not fit the teacher's state (e.g. an older checkpoint)."""


def train_run(
    teacher: Teacher,
    run_id: str,
    learner: Learner,
    checkpoint_dir: Path | None = None,
    worker: str | None = None,
    on_epoch: EpochCallback | None = None,
    max_epochs: int | None = None,
    interrupt: threading.Event | None = None,
) -> Assignment:
    """Train `run_id` until the teacher says stop; the last answer.

    Also returns early after `max_epochs` epochs, or at the first epoch end after
    `interrupt` is set (a worker shutting down cleanly).
    """
    run = teacher.run(run_id)
    assignment = _resume(teacher, run, learner, checkpoint_dir, worker)
    trained = 0
    while not assignment.stop and (max_epochs is None or trained < max_epochs):
        if interrupt is not None and interrupt.is_set():
            break
        if assignment.evaluate:
            _evaluate(teacher, run, learner, assignment.epoch - 1)
        if learner.current_task != assignment.task_id:
            reset_lr, keep = _change_flags(run, assignment)
            learner.switch_task(assignment.task_id, reset_lr, keep)
        episodes, stats = learner.train_epoch(assignment.task_id)
        summary = EpochSummary(
            run_id=run_id,
            epoch=assignment.epoch,
            task_id=assignment.task_id,
            env_steps=run.spec.steps_per_epoch,
            episodes=episodes,
            learner=stats,
            worker=worker,
        )
        if checkpoint_dir is not None:
            learner.save_checkpoint(checkpoint_dir, {"pending": summary.model_dump(mode="json")})
        assignment = teacher.report(summary)
        trained += 1
        if on_epoch is not None:
            on_epoch(summary, assignment)
    if assignment.stop and assignment.evaluate:
        _evaluate(teacher, run, learner, assignment.epoch - 1)
    return assignment


def _resume(
    teacher: Teacher,
    run: RunPublic,
    learner: Learner,
    checkpoint_dir: Path | None,
    worker: str | None,
) -> Assignment:
    """Reload the checkpoint (if any), re-send its pending summary, return what to do next."""
    assignment = teacher.assignment(run.id)
    extra = learner.load_checkpoint(checkpoint_dir) if checkpoint_dir is not None else None
    if extra is None:
        if assignment.epoch != 0:
            log.warning(
                "run %s is at epoch %d but no checkpoint: training on from fresh weights",
                run.id,
                assignment.epoch,
            )
        return assignment
    # re-sent as this worker's: after a takeover the checkpoint was written by another
    pending = EpochSummary.model_validate(extra["pending"]).model_copy(update={"worker": worker})
    if pending.epoch == assignment.epoch:  # trained and saved, but the report never landed
        log.info("re-sending epoch %d of run %s from the checkpoint", pending.epoch, run.id)
        return teacher.report(pending)
    if pending.epoch == assignment.epoch - 1:  # the report landed: carry on
        return assignment
    raise ResumeMismatch(
        f"checkpoint holds epoch {pending.epoch} but the teacher expects epoch "
        f"{assignment.epoch} of run {run.id}"
    )


def _change_flags(run: RunPublic, assignment: Assignment) -> tuple[bool, bool]:
    """The teacher's flags for a task change; the run's settings after a resume."""
    if assignment.task_changed:
        return assignment.reset_lr, assignment.keep_multiplier
    on_change = run.spec.on_task_change
    return on_change.reset_lr, on_change.keep_multiplier


def _evaluate(teacher: Teacher, run: RunPublic, learner: Learner, after_epoch: int) -> None:
    episodes = learner.evaluate(run.target_task, run.spec.eval_episodes)
    teacher.evaluate(
        EvaluationSummary(
            run_id=run.id, epoch=after_epoch, task_id=run.target_task, episodes=episodes
        )
    )
