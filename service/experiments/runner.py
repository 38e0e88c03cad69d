"""`experiment run`: teacher, runs, workers, report, in that order.

The teacher is either given (`--teacher URL --zenoh ADDR`) or started here on
`<workdir>/teacher.db`. Everything the report needs lives on the teacher, so an
interrupted experiment is continued by running the same command again.
"""

import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlparse

from rich.console import Console

from service.experiments.client import TeacherApi
from service.experiments.local_teacher import write_address
from service.experiments.plan import plan_runs
from service.experiments.progress import ProgressView
from service.experiments.spec import ExperimentSpec
from service.experiments.supervisor import Outcome, Supervisor
from service.experiments.sync import bind_runs
from service.process import TeacherProcess

DEFAULT_ROOT = Path("artifacts/experiments")


def default_workdir(name: str) -> Path:
    return DEFAULT_ROOT / name


def default_zenoh(url: str) -> str:
    """The Zenoh endpoint a teacher at `url` has by default (same host, port 7447)."""
    return f"tcp/{urlparse(url).hostname or '127.0.0.1'}:7447"


@dataclass
class RunResult:
    outcome: Outcome
    report_dir: Path | None
    seconds: float


def run_experiment(
    spec: ExperimentSpec,
    workdir: Path,
    console: Console,
    teacher: str | None = None,
    zenoh: str | None = None,
    token: str | None = None,
    parallel: int | None = None,
    report: bool = True,
) -> RunResult:
    """Create (or reuse) the runs, train them with local workers, then write the report."""
    started = time.monotonic()
    workdir.mkdir(parents=True, exist_ok=True)
    with ExitStack() as stack:
        if teacher is None:
            local = stack.enter_context(
                TeacherProcess(workdir / "teacher.db", log_path=workdir / "teacher.log")
            )
            teacher, zenoh = local.url, local.zenoh
            write_address(workdir / "teacher.json", teacher, zenoh)
            stack.callback((workdir / "teacher.json").unlink, missing_ok=True)
            console.print(f"teacher started: REST {teacher}, zenoh {zenoh}, db {local.db_path}")
        zenoh = zenoh or default_zenoh(teacher)
        api = stack.enter_context(TeacherApi(teacher, token))
        planned = plan_runs(spec)
        bound = bind_runs(api, spec.name, planned)
        runs = [(plan, run) for plan, run in bound if run is not None]
        total = sum(plan.create.epoch_budget for plan, _ in runs)
        console.print(
            f"experiment {spec.name}: {len(runs)} runs, {total} epochs, "
            f"{parallel or spec.parallel} workers in parallel, logs in {workdir / 'logs'}"
        )
        supervisor = Supervisor(api, zenoh, workdir, parallel or spec.parallel, spec.max_restarts)
        with ProgressView(console, api, spec.name, total) as view:
            supervisor.on_tick = view
            outcome = supervisor.run(runs)
        report_dir = None
        if report:
            from service.experiments.report import build_report

            report_dir = build_report(api, spec.name, workdir / "report", spec=spec).directory
    return RunResult(outcome, report_dir, time.monotonic() - started)
