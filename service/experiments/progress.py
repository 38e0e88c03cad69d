"""Overall progress of an experiment, read from the teacher (the workers' own bars go to logs).

On a terminal: a live bar of epochs done plus one line per active worker. Elsewhere (a log
file, CI): one plain line every `log_every` seconds, so a background run stays readable.
"""

import time
from datetime import datetime

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from schemas import RunPublic
from service.experiments.client import TeacherApi, TeacherError
from service.experiments.supervisor import Outcome, Worker


class ProgressView:
    """An `on_tick` for `Supervisor`; a context manager around the live display."""

    def __init__(
        self,
        console: Console,
        api: TeacherApi,
        experiment: str,
        total_epochs: int,
        refresh_seconds: float = 2.0,
        log_every: float = 60.0,
    ) -> None:
        self.console = console
        self.api = api
        self.experiment = experiment
        self.total = total_epochs
        self.refresh_seconds = refresh_seconds
        self.log_every = log_every
        self.live = console.is_terminal
        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
        )
        self._bar = self._progress.add_task(f"{experiment}: epochs", total=total_epochs)
        self._workers: dict[str, int] = {}
        self._last_fetch = 0.0
        self._last_log = 0.0
        self._started = time.monotonic()

    def __enter__(self) -> "ProgressView":
        if self.live:
            self._progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.live:
            self._progress.stop()

    def __call__(self, active: list[Worker], outcome: Outcome) -> None:
        now = time.monotonic()
        if now - self._last_fetch < self.refresh_seconds:
            return
        self._last_fetch = now
        try:
            runs = {run.id: run for run in self.api.experiment_runs(self.experiment)}
        except TeacherError:
            return
        done = sum(min(run.next_epoch, run.spec.epoch_budget) for run in runs.values())
        if self.live:
            self._update_live(runs, active, done)
        elif now - self._last_log >= self.log_every:
            self._last_log = now
            self._log_line(runs, active, outcome, done)

    def _update_live(self, runs: dict[str, RunPublic], active: list[Worker], done: int) -> None:
        self._progress.update(self._bar, completed=done)
        live_ids = {w.run_id for w in active}
        for run_id in [r for r in self._workers if r not in live_ids]:
            self._progress.remove_task(self._workers.pop(run_id))
        for worker in active:
            run = runs.get(worker.run_id)
            if run is None:
                continue
            if worker.run_id not in self._workers:
                self._workers[worker.run_id] = self._progress.add_task(
                    "", total=run.spec.epoch_budget
                )
            self._progress.update(
                self._workers[worker.run_id],
                completed=run.next_epoch,
                description=f"  {worker.plan.name}: {_run_state(run)}",
            )

    def _log_line(
        self, runs: dict[str, RunPublic], active: list[Worker], outcome: Outcome, done: int
    ) -> None:
        minutes = (time.monotonic() - self._started) / 60
        workers = "; ".join(
            f"{w.plan.name} {_run_state(runs[w.run_id])}" for w in active if w.run_id in runs
        )
        restarts = sum(outcome.restarts.values())
        self.console.print(
            f"{datetime.now():%H:%M:%S} {self.experiment}: {done}/{self.total} epochs "
            f"({minutes:.1f} min), {len(outcome.finished)} runs done, {restarts} restarts | "
            f"{workers}",
            soft_wrap=True,
        )


def _run_state(run: RunPublic) -> str:
    ma_cost = "-" if run.ma_cost is None else f"{run.ma_cost:.1f}"
    return (
        f"epoch {run.next_epoch}/{run.spec.epoch_budget} task {run.current_task}/"
        f"{run.target_task} cost {ma_cost} regret {run.regret:.0f}"
    )
