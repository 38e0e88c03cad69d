"""Per-run metric columns for the compare page, cached and kept current by the core's events.

Even the core's metric-only read costs time per epoch, so a page comparing 30 runs
that refreshes every 2 s while they train could not
re-read them all each time. The cache keeps compact columns per run and appends to them
from the core's `epoch` events, which carry exactly the stored per-epoch metrics (task,
MA return, MA cost, regret). An entry is used only while its epoch count equals the run's
`next_epoch`; any gap (a missed event, another teacher process on the same database)
falls back to a full read, so the cache can be stale for no longer than one call.
"""

import math
import threading
from array import array
from collections import OrderedDict
from dataclasses import dataclass, field

from schemas import RunEvent, RunPublic
from service.teacher import TeacherService

NAN = math.nan


@dataclass
class RunColumns:
    """The metrics of every epoch of one run (NaN where the core stored None)."""

    next_epoch: int
    task: array = field(default_factory=lambda: array("i"))
    ma_return: array = field(default_factory=lambda: array("d"))
    ma_cost: array = field(default_factory=lambda: array("d"))
    regret: array = field(default_factory=lambda: array("d"))
    eval_return: float | None = None
    eval_cost: float | None = None

    def append(self, task: int, ma_return: float | None, ma_cost: float | None, regret: float):
        self.task.append(task)
        self.ma_return.append(NAN if ma_return is None else ma_return)
        self.ma_cost.append(NAN if ma_cost is None else ma_cost)
        self.regret.append(regret)

    def copy(self) -> "RunColumns":
        return RunColumns(
            self.next_epoch,
            self.task[:],
            self.ma_return[:],
            self.ma_cost[:],
            self.regret[:],
            self.eval_return,
            self.eval_cost,
        )


def read_columns(teacher: TeacherService, run_id: str) -> RunColumns:
    """The columns of a run, from the core's stored metrics (no summaries parsed)."""
    points = teacher.metric_columns(run_id)
    columns = RunColumns(next_epoch=len(points))
    for point in points:
        columns.append(point.task_id, point.ma_return, point.ma_cost, point.regret)
    evaluations = teacher.evaluations(run_id)
    if evaluations:
        last = evaluations[-1]
        columns.eval_return, columns.eval_cost = last.mean_return, last.mean_cost
    return columns


class ColumnCache:
    """Columns of recently compared runs, least recently used dropped beyond `max_runs`."""

    def __init__(self, teacher: TeacherService, max_runs: int = 256) -> None:
        self.teacher = teacher
        self.max_runs = max_runs
        self._lock = threading.Lock()
        self._runs: OrderedDict[str, RunColumns] = OrderedDict()
        teacher.subscribe(self._on_event)

    def close(self) -> None:
        self.teacher.unsubscribe(self._on_event)

    def columns(self, run: RunPublic) -> RunColumns:
        """A private copy of the run's columns, current as of `run.next_epoch`."""
        with self._lock:
            cached = self._runs.get(run.id)
            if cached is not None and cached.next_epoch == run.next_epoch:
                self._runs.move_to_end(run.id)
                return cached.copy()
        fresh = read_columns(self.teacher, run.id)  # outside the lock: it is the slow part
        with self._lock:
            self._runs[run.id] = fresh.copy()
            self._runs.move_to_end(run.id)
            while len(self._runs) > self.max_runs:
                self._runs.popitem(last=False)
        return fresh

    def _on_event(self, event: RunEvent) -> None:
        """On the committing thread: extend an entry by exactly one epoch, or drop it."""
        with self._lock:
            cached = self._runs.get(event.run_id)
            if cached is None:
                return
            data = event.data
            if event.kind == "epoch" and cached.next_epoch == event.epoch - 1:
                cached.append(data["task_id"], data["ma_return"], data["ma_cost"], data["regret"])
                cached.next_epoch = event.epoch
            elif event.kind == "evaluation":
                cached.eval_return, cached.eval_cost = data["mean_return"], data["mean_cost"]
            elif event.kind in {"epoch", "deleted"}:
                del self._runs[event.run_id]
