"""Local trainer workers: at most `parallel` at a time, each single-threaded, restarted on a crash.

A worker is `python -m service.cli train --run ID --transport zenoh ...`: exactly the
command `experiment plan` prints for a cluster. A worker that exits non-zero (or is killed)
is started again, up to `max_restarts` times per run; it resumes from its checkpoint and the
teacher's idempotent reporting makes the resumed run identical to an uninterrupted one.
The live workers are listed in `workers.json` (pid, attempt, log) for operators.
"""

import json
import os
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

from schemas import RunPublic, RunStatus
from service.experiments.client import TeacherApi, TeacherUnavailable
from service.experiments.plan import PlannedRun, worker_command

SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
DONE = {RunStatus.FINISHED, RunStatus.FAILED}
T = TypeVar("T")


@dataclass
class Worker:
    """One live trainer process."""

    plan: PlannedRun
    run_id: str
    proc: subprocess.Popen[bytes]
    log_path: Path
    attempt: int
    started: float = field(default_factory=time.monotonic)


@dataclass
class Outcome:
    """How the supervision ended."""

    finished: list[str] = field(default_factory=list)
    gave_up: list[str] = field(default_factory=list)
    restarts: dict[str, int] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.gave_up


Tick = Callable[[list[Worker], Outcome], None]


class Supervisor:
    """Runs the workers of bound runs until each run is finished (or given up)."""

    def __init__(
        self,
        api: TeacherApi,
        zenoh: str,
        workdir: Path,
        parallel: int,
        max_restarts: int,
        on_tick: Tick | None = None,
        poll_seconds: float = 0.5,
        teacher_patience: float = 300.0,
    ) -> None:
        self.api = api
        self.zenoh = zenoh
        self.workdir = workdir
        self.parallel = parallel
        self.max_restarts = max_restarts
        self.on_tick = on_tick
        self.poll_seconds = poll_seconds
        self.teacher_patience = teacher_patience
        self.checkpoints = workdir / "checkpoints"
        self.logs = workdir / "logs"

    def run(self, runs: list[tuple[PlannedRun, RunPublic]]) -> Outcome:
        outcome = Outcome()
        queue: deque[tuple[PlannedRun, RunPublic]] = deque()
        for plan, run in runs:
            if run.status in DONE:
                outcome.finished.append(run.id)
            else:
                queue.append((plan, run))
        active: list[Worker] = []
        try:
            while queue or active:
                while queue and len(active) < self.parallel:
                    plan, run = queue.popleft()
                    worker = self._launch(plan, run, outcome.restarts.get(run.id, 0))
                    if worker is None:
                        outcome.skipped.append(run.id)
                    else:
                        active.append(worker)
                self._write_state(active)
                for worker in [w for w in active if w.proc.poll() is not None]:
                    active.remove(worker)
                    retry = self._finished(worker, outcome)
                    if retry:
                        queue.appendleft((worker.plan, self._patient(self.api.run, worker.run_id)))
                if self.on_tick is not None:
                    self.on_tick(active, outcome)
                time.sleep(self.poll_seconds)
        finally:
            for worker in active:  # Ctrl-C or an error: leave resumable runs behind
                worker.proc.terminate()
            for worker in active:
                try:
                    worker.proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    worker.proc.kill()
            self._write_state([])
        return outcome

    def _launch(self, plan: PlannedRun, run: RunPublic, attempt: int) -> Worker | None:
        """Start the run at the teacher if new, then its worker; None if done or stopped."""
        current = self._patient(self.api.run, run.id)
        if current.status in DONE or current.status == RunStatus.STOPPED:
            return None  # a user stopped it: `safestep runs start ID` and run again to resume
        if current.status == RunStatus.CREATED:
            self._patient(self.api.start, run.id)
        self.logs.mkdir(parents=True, exist_ok=True)
        log_path = self.logs / f"{run.id}.log"
        program = (sys.executable, "-m", "service.cli")
        command = worker_command(run.id, self.zenoh, str(self.checkpoints), program)
        with log_path.open("ab") as log:
            log.write(f"\n=== {plan.name} attempt {attempt} ===\n".encode())
            log.flush()
            proc = subprocess.Popen(
                command,
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, **SINGLE_THREADED, "COLUMNS": "160"},
            )
        return Worker(plan, run.id, proc, log_path, attempt)

    def _finished(self, worker: Worker, outcome: Outcome) -> bool:
        """Book a worker's exit; True when it must be started again."""
        code = worker.proc.returncode
        status = self._patient(self.api.run, worker.run_id).status
        if code == 0 and status in DONE:
            outcome.finished.append(worker.run_id)
            return False
        if code == 0 and status == RunStatus.STOPPED:  # stopped by a user: respect it
            outcome.skipped.append(worker.run_id)
            return False
        restarts = outcome.restarts.get(worker.run_id, 0) + 1
        outcome.restarts[worker.run_id] = restarts
        if restarts > self.max_restarts:
            outcome.gave_up.append(worker.run_id)
            return False
        return True

    def _patient(self, call: Callable[[str], T], run_id: str) -> T:
        """Retry while the teacher is down (a restarting teacher must not end the experiment;
        the workers wait for it too)."""
        deadline = time.monotonic() + self.teacher_patience
        while True:
            try:
                return call(run_id)
            except TeacherUnavailable:
                if time.monotonic() > deadline:
                    raise
                time.sleep(2.0)

    def _write_state(self, active: list[Worker]) -> None:
        state = {
            w.run_id: {
                "pid": w.proc.pid,
                "name": w.plan.name,
                "attempt": w.attempt,
                "log": str(w.log_path),
            }
            for w in active
        }
        path = self.workdir / "workers.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(state, indent=1) + "\n")
        tmp.replace(path)
