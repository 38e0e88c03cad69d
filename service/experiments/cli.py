"""`safestep experiment run | plan | report`: experiments as data, on one machine or a cluster.

The experiment modules are imported inside the commands: `service.cli` imports this app,
and every trainer worker imports `service.cli`, so it stays light.
"""

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

if TYPE_CHECKING:
    from service.experiments.spec import ExperimentSpec

experiment_app = typer.Typer(help="Baseline vs curricula across algorithms and seeds.")
console = Console()

SpecArg = Annotated[Path, typer.Argument(help="Experiment YAML, e.g. experiments/small.yaml.")]
TeacherOpt = Annotated[
    str | None,
    typer.Option(help="REST address of a running teacher (default: start one here)."),
]
ZenohOpt = Annotated[
    str | None, typer.Option(help="The teacher's Zenoh endpoint (default: its host, 7447).")
]
TokenOpt = Annotated[
    str | None, typer.Option("--token", envvar="SAFESTEP_API_TOKEN", help="API token.")
]
WorkdirOpt = Annotated[
    Path | None,
    typer.Option(help="Checkpoints, logs, teacher db, report (artifacts/experiments/NAME)."),
]


def _load(path: Path) -> "ExperimentSpec":
    from service.experiments.spec import SpecError, load_spec

    try:
        return load_spec(path)
    except SpecError as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2) from exc


@experiment_app.command("run")
def run(
    spec_file: SpecArg,
    teacher: TeacherOpt = None,
    zenoh: ZenohOpt = None,
    token: TokenOpt = None,
    workdir: WorkdirOpt = None,
    parallel: Annotated[int | None, typer.Option(help="Workers at a time (spec: parallel).")] = (
        None
    ),
    report: Annotated[bool, typer.Option(help="Write the report when done.")] = True,
) -> None:
    """Create the runs (reusing existing ones), train them locally, write the report."""
    from service.experiments.client import TeacherError
    from service.experiments.runner import default_workdir, run_experiment
    from service.experiments.sync import SpecMismatch

    spec = _load(spec_file)
    try:
        result = run_experiment(
            spec,
            workdir or default_workdir(spec.name),
            console,
            teacher=teacher,
            zenoh=zenoh,
            token=token,
            parallel=parallel,
            report=report,
        )
    except (TeacherError, SpecMismatch, RuntimeError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(1) from exc
    except KeyboardInterrupt:
        console.print("interrupted: workers stopped; run the same command again to continue")
        raise typer.Exit(130) from None
    outcome = result.outcome
    console.print(
        f"{spec.name}: {len(outcome.finished)} runs finished, "
        f"{sum(outcome.restarts.values())} worker restarts, {result.seconds / 60:.1f} min"
    )
    if result.report_dir is not None:
        console.print(f"report: {result.report_dir / 'index.html'}")
    if not outcome.ok:
        console.print(f"[red]gave up on runs:[/red] {', '.join(outcome.gave_up)}")
        raise typer.Exit(1)


@experiment_app.command("plan")
def plan(
    spec_file: SpecArg,
    teacher: TeacherOpt = None,
    zenoh: ZenohOpt = None,
    token: TokenOpt = None,
    checkpoints: Annotated[
        str, typer.Option(help="Checkpoint root on a file system all workers see.")
    ] = "runs",
    slurm: Annotated[bool, typer.Option(help="A Slurm array script instead of commands.")] = False,
    hours: Annotated[int, typer.Option(help="Slurm time limit per worker.")] = 24,
) -> None:
    """Print the worker commands (or a Slurm array script) for a cluster, one teacher.

    With --teacher the runs are created there (or reused) and started, and the commands
    name their ids; without, only the planned runs are listed.
    """
    from service.experiments.client import TeacherApi, TeacherError
    from service.experiments.plan import (
        describe_policy,
        describe_task_change,
        plan_runs,
        shell_commands,
        slurm_script,
    )
    from service.experiments.runner import default_zenoh
    from service.experiments.sync import SpecMismatch, bind_runs

    spec = _load(spec_file)
    planned = plan_runs(spec)
    if teacher is None:
        table = Table("run", "target", "epochs", "policy", "on task change")
        for p in planned:
            table.add_row(
                p.name,
                str(p.target),
                str(p.create.epoch_budget),
                describe_policy(p.create),
                describe_task_change(p.create),
            )
        console.print(table)
        total = sum(p.create.epoch_budget for p in planned)
        console.print(f"{len(planned)} runs, {total} epochs; add --teacher URL for commands")
        return
    try:
        with TeacherApi(teacher, token) as api:
            bound = bind_runs(api, spec.name, planned)
            for _, run in bound:  # a worker cannot train a run that was never started
                if run is not None and run.status == "created":
                    api.start(run.id)
    except (TeacherError, SpecMismatch) as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(1) from exc
    runs = [(p, run.id) for p, run in bound if run is not None]
    address = zenoh or default_zenoh(teacher)
    if slurm:
        text = slurm_script(spec.name, runs, address, checkpoints, spec.max_restarts, hours)
    else:
        text = shell_commands(runs, address, checkpoints)
    typer.echo(text, nl=False)


@experiment_app.command("report")
def report(
    name: Annotated[str, typer.Argument(help="Experiment name (label experiment=NAME).")],
    teacher: TeacherOpt = None,
    token: TokenOpt = None,
    db: Annotated[
        Path | None,
        typer.Option(help="Teacher database to read when no teacher runs (default: workdir's)."),
    ] = None,
    workdir: WorkdirOpt = None,
    out: Annotated[Path | None, typer.Option(help="Report directory (workdir/report).")] = None,
    spec_file: Annotated[
        Path | None, typer.Option("--spec", help="The experiment YAML, for variant order.")
    ] = None,
) -> None:
    """Rebuild the report from the teacher's stored data (also while runs are in progress)."""
    from service.experiments.client import TeacherError
    from service.experiments.report import build_report
    from service.experiments.report.source import open_teacher
    from service.experiments.runner import default_workdir

    workdir = workdir or default_workdir(name)
    spec = _load(spec_file) if spec_file else None
    try:
        with open_teacher(workdir, teacher, db, token) as api:
            result = build_report(api, name, out or workdir / "report", spec=spec)
    except (TeacherError, RuntimeError, LookupError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(1) from exc
    typer.echo(result.markdown_table)
    console.print(f"report: {result.directory / 'index.html'}")
