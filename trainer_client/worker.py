"""`safestep worker`: slots that claim started runs at the teacher and train them to the end.

Each slot is a separate single-threaded process holding at most one run. It claims the
oldest started run nobody holds (an atomic claim at the teacher), renews its lease with
heartbeats (and with every epoch report), trains with the usual loop until the teacher
says stop, releases the run and claims the next. A slot that dies lets its lease expire;
the next slot to claim the run resumes it from the checkpoint location recorded at the
teacher. Idle slots wait for run events over Zenoh and also ask for the backlog
periodically, so nothing depends on an event being seen live.
"""

import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from schemas import CurriculumSpec, RunEvent, RunPublic
from schemas.lease import ClaimRequest, Heartbeat, LeaseGrant
from trainer_client.loop import Learner, train_run
from trainer_client.teacher import Teacher, TeacherError

log = logging.getLogger(__name__)

LearnerFactory = Callable[[RunPublic, CurriculumSpec, Path], Learner]


def omnisafe_learner(run: RunPublic, curriculum: CurriculumSpec, run_dir: Path) -> Learner:
    from trainer_client.learner import CurriculumLearner, LearnerConfig

    config = LearnerConfig.for_run(run.spec, log_dir=run_dir / "logs")
    return CurriculumLearner(config, curriculum)


def scripted_learner(epoch_seconds: float) -> LearnerFactory:
    """Instant learners for drills and tests (see `trainer_client.scripted`)."""
    from trainer_client.scripted import ScriptedLearner

    def make(run: RunPublic, curriculum: CurriculumSpec, run_dir: Path) -> Learner:
        return ScriptedLearner(seed=run.spec.seed, epoch_seconds=epoch_seconds)

    return make


class _Heartbeats:
    """Renews a lease from a background thread while an epoch trains."""

    def __init__(self, teacher: Teacher, beat: Heartbeat, interval: float) -> None:
        self.lost = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(teacher, beat, interval), daemon=True
        )

    def __enter__(self) -> "_Heartbeats":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=10)

    def _run(self, teacher: Teacher, beat: Heartbeat, interval: float) -> None:
        while not self._stop.wait(interval):
            try:
                teacher.heartbeat(beat)
            except TeacherError as exc:
                log.warning("heartbeat for run %s refused: %s", beat.run_id, exc)
                self.lost.set()
                return
            except Exception as exc:  # unreachable teacher: the report path retries
                log.warning("heartbeat for run %s failed: %s", beat.run_id, exc)


class Slot:
    """One worker slot: claim, train, release, repeat."""

    def __init__(
        self,
        teacher: Teacher,
        worker: str,
        checkpoints: Path,
        make_learner: LearnerFactory,
        algos: list[str] | None = None,
        idle_poll: float = 5.0,
    ) -> None:
        self.teacher = teacher
        self.worker = worker
        self.checkpoints = checkpoints
        self.make_learner = make_learner
        self.algos = algos
        self.idle_poll = idle_poll
        self.wake = threading.Event()
        self.stopping = threading.Event()

    def on_event(self, event: RunEvent) -> None:
        """A run was started, stopped or released: an idle slot should look again."""
        if event.kind in {"status", "lease", "created"}:
            self.wake.set()

    def run_forever(self, max_runs: int | None = None) -> int:
        """Claim and train runs until stopped (or `max_runs` runs done); runs trained."""
        done = 0
        while not self.stopping.is_set() and (max_runs is None or done < max_runs):
            self.wake.clear()
            grant = self.teacher.claim(ClaimRequest(worker=self.worker, algos=self.algos)).grant
            if grant is None:
                self.wake.wait(self.idle_poll)
                continue
            self.train(grant)
            done += 1
        return done

    def train(self, grant: LeaseGrant) -> None:
        run = grant.run
        run_dir = self.checkpoints / run.id
        checkpoint = Path(grant.checkpoint_uri) if grant.checkpoint_uri else run_dir / "checkpoint"
        beat = Heartbeat(run_id=run.id, worker=self.worker, checkpoint_uri=str(checkpoint))
        self.teacher.heartbeat(beat)  # records where the checkpoint lives
        log.info("%s: training run %s from epoch %d", self.worker, run.id, run.next_epoch)
        learner = self.make_learner(run, self.teacher.curriculum(run.id), run_dir)
        try:
            with _Heartbeats(self.teacher, beat, max(0.5, grant.lease_seconds / 3)):
                last = train_run(
                    self.teacher,
                    run.id,
                    learner,
                    checkpoint,
                    worker=self.worker,
                    interrupt=self.stopping,
                )
            log.info("%s: run %s %s (%s)", self.worker, run.id, last.status, last.reason)
        except TeacherError as exc:
            if exc.code != "lease_lost":
                raise
            log.warning("%s: lost run %s: %s", self.worker, run.id, exc.detail)
            return
        finally:
            close = getattr(learner, "close", None)
            if close is not None:
                close()
        self.teacher.release(beat)


def run_slot(
    teacher: Teacher,
    worker: str,
    checkpoints: Path,
    make_learner: LearnerFactory,
    algos: list[str] | None,
    idle_poll: float,
) -> None:
    """One slot in this process, woken by run events when the transport offers them."""
    slot = Slot(teacher, worker, checkpoints, make_learner, algos, idle_poll)

    def stop() -> None:
        slot.stopping.set()
        slot.wake.set()

    # A signal handler must not take the locks it may have interrupted (Event.set would
    # deadlock on a second SIGTERM): hand the work to a thread.
    signal.signal(signal.SIGTERM, lambda *_: threading.Thread(target=stop).start())
    subscribe = getattr(teacher, "subscribe", None)
    subscriber = subscribe(slot.on_event) if subscribe is not None else None
    try:
        slot.run_forever()
    finally:
        if subscriber is not None:
            subscriber.undeclare()


def supervise_slots(slot_command: Callable[[int], list[str]], slots: int, restarts: int) -> None:
    """Keep `slots` slot processes alive (single-threaded each); restart crashed ones."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    procs = {i: subprocess.Popen(slot_command(i), env=env) for i in range(slots)}
    left = {i: restarts for i in range(slots)}

    def stop(*_: object) -> None:
        for proc in procs.values():
            proc.terminate()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    try:
        while procs:
            time.sleep(0.5)
            for i, proc in list(procs.items()):
                code = proc.poll()
                if code is None:
                    continue
                if code in (0, -signal.SIGTERM) or left[i] == 0:
                    del procs[i]
                    continue
                left[i] -= 1
                log.warning("slot %d exited with %s; restarting (%d left)", i, code, left[i])
                procs[i] = subprocess.Popen(slot_command(i), env=env)
    finally:
        stop()
        for proc in procs.values():
            proc.wait(timeout=30)


def slot_argv(argv: list[str], index: int) -> list[str]:
    """The command line of slot `index`: this worker's own arguments, one slot, in-process."""
    return [sys.executable, "-m", "service.cli", "worker", *argv, "--slot-index", str(index)]
