"""`safestep train` and `safestep demo`: the trainer worker and the newcomer's first look.

Heavy imports (torch, OmniSafe, Safety-Gymnasium) happen inside the commands, so the rest of
the CLI stays quick.
"""

import logging
import os
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from schemas import Assignment, EpochSummary
from trainer_client.teacher import Teacher

console = Console()


def _progress_line(teacher: Teacher, run_id: str, assignment: Assignment) -> str:
    run = teacher.run(run_id)
    ma_return = "-" if run.ma_return is None else f"{run.ma_return:.2f}"
    ma_cost = "-" if run.ma_cost is None else f"{run.ma_cost:.2f}"
    return (
        f"epoch {assignment.epoch} task {assignment.task_id}/{run.target_task} "
        f"MA return {ma_return} MA cost {ma_cost} regret {run.regret:.1f}"
    )


def train_worker(
    teacher: Teacher,
    run_id: str,
    algo: str | None,
    checkpoint_root: Path,
    worker: str,
    max_epochs: int | None = None,
) -> Assignment:
    """Train one run with the OmniSafe learner until the teacher says stop; last answer."""
    from trainer_client.learner import CurriculumLearner, LearnerConfig
    from trainer_client.loop import train_run

    run = teacher.run(run_id)
    curriculum = teacher.curriculum(run_id)
    overrides = {"algo": algo} if algo else {}
    config = LearnerConfig.for_run(run.spec, log_dir=checkpoint_root / run_id / "logs", **overrides)
    with (
        CurriculumLearner(config, curriculum) as learner,
        Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=False,
        ) as progress,
    ):
        bar = progress.add_task(f"run {run_id}", total=run.spec.epoch_budget)
        progress.update(bar, completed=run.next_epoch)

        def on_epoch(summary: EpochSummary, assignment: Assignment) -> None:
            line = _progress_line(teacher, run_id, assignment)
            progress.update(bar, completed=assignment.epoch, description=f"{run_id} {line}")

        return train_run(
            teacher,
            run_id,
            learner,
            checkpoint_dir=checkpoint_root / run_id / "checkpoint",
            worker=worker,
            on_epoch=on_epoch,
            max_epochs=max_epochs,
        )


def train(
    run: Annotated[str, typer.Option("--run", help="Run id at the teacher.")],
    transport: Annotated[str, typer.Option(help="zenoh or rest.")] = "zenoh",
    teacher: Annotated[
        str | None,
        typer.Option(help="tcp/HOST:7447 (zenoh) or http://HOST:8000 (rest)."),
    ] = None,
    algo: Annotated[
        str | None, typer.Option(help="OmniSafe algorithm (default: the run's algo label).")
    ] = None,
    token: Annotated[str | None, typer.Option(envvar="SAFESTEP_API_TOKEN", help="Token.")] = None,
    checkpoints: Annotated[
        Path, typer.Option(help="Per-run directories for checkpoints and logs.")
    ] = Path("runs"),
    max_epochs: Annotated[int | None, typer.Option(help="Stop after this many epochs.")] = None,
) -> None:
    """Train a run: ask the teacher for the task, train, report, follow; resumes when killed."""
    from trainer_client.connect import connect_teacher
    from trainer_client.teacher import TeacherError

    logging.basicConfig(level=logging.WARNING)
    address = teacher or ("tcp/127.0.0.1:7447" if transport == "zenoh" else "http://127.0.0.1:8000")
    try:
        client = connect_teacher(transport, address, token)
    except ValueError as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2) from exc
    worker = f"{os.uname().nodename}:{os.getpid()}"
    try:
        last = train_worker(client, run, algo, checkpoints, worker, max_epochs)
    except TeacherError as exc:
        console.print(f"[red]teacher refused:[/red] {exc}")
        raise typer.Exit(1) from exc
    finally:
        client.close()
    console.print(f"run {run}: {last.status} ({last.reason})")


def worker(
    teacher: Annotated[
        str, typer.Option(help="tcp/HOST:7447 (zenoh) or http://HOST:8000 (rest).")
    ] = "tcp/127.0.0.1:7447",
    transport: Annotated[str, typer.Option(help="zenoh (woken by run events) or rest.")] = "zenoh",
    algos: Annotated[
        str | None, typer.Option(help="Comma-separated algo labels this worker trains.")
    ] = None,
    slots: Annotated[int, typer.Option(min=1, help="Runs trained at once (a process each).")] = 1,
    checkpoints: Annotated[
        Path, typer.Option(help="Checkpoint root (shared between workers for takeovers).")
    ] = Path("runs"),
    name: Annotated[str | None, typer.Option(help="Worker name (default host-pid).")] = None,
    token: Annotated[str | None, typer.Option(envvar="SAFESTEP_API_TOKEN", help="Token.")] = None,
    idle_poll: Annotated[float, typer.Option(help="Seconds between backlog queries.")] = 5.0,
    restarts: Annotated[int, typer.Option(help="Restarts of a crashed slot.")] = 10,
    scripted: Annotated[
        float | None, typer.Option(hidden=True, help="Scripted learner, seconds per epoch.")
    ] = None,
    slot_index: Annotated[int | None, typer.Option(hidden=True)] = None,
) -> None:
    """Claim started runs at the teacher and train them (each slot its own process)."""
    from trainer_client import worker as pool
    from trainer_client.connect import connect_teacher

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    name = name or f"{os.uname().nodename}-{os.getpid()}"
    if slot_index is None:
        argv = [
            "--teacher",
            teacher,
            "--transport",
            transport,
            "--checkpoints",
            str(checkpoints),
            "--name",
            name,
            "--idle-poll",
            str(idle_poll),
        ]
        argv += ["--algos", algos] if algos else []
        argv += ["--scripted", str(scripted)] if scripted is not None else []
        console.print(f"worker {name}: {slots} slot(s) on {teacher}")
        pool.supervise_slots(lambda i: pool.slot_argv(argv, i), slots, restarts)
        return
    make_learner = (
        pool.scripted_learner(scripted) if scripted is not None else pool.omnisafe_learner
    )
    with connect_teacher(transport, teacher, token) as client:
        pool.run_slot(
            client,
            f"{name}/{slot_index}",
            checkpoints,
            make_learner,
            algos.split(",") if algos else None,
            idle_poll,
        )
