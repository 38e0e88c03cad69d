"""`safestep`: run the teacher and manage runs from a shell.

Run management talks to a teacher over REST (`--teacher`, env SAFESTEP_URL), so the CLI
works against a local daemon and a remote one alike.
"""

import contextlib
import json
import logging
from pathlib import Path
from typing import Annotated, Any

import httpx
import typer
from pydantic import TypeAdapter, ValidationError
from rich.console import Console
from rich.table import Table

from schemas import WIRE_MODELS, PolicySpec, Progression, RunCreate, RunPublic, RunsPublic
from schemas.policy import POLICY_KINDS
from schemas.run import parse_labels
from service.errors import describe_validation_error
from service.experiments.cli import experiment_app
from trainer_client.cli import train, worker

app = typer.Typer(help="safestep: a curriculum teacher for safe reinforcement learning.")
runs_app = typer.Typer(help="Create, inspect, start and stop runs.")
schema_app = typer.Typer(help="The wire format as JSON Schema.")
app.add_typer(runs_app, name="runs")
app.add_typer(schema_app, name="schema")
app.add_typer(experiment_app, name="experiment")
console = Console()

TeacherOpt = Annotated[
    str, typer.Option("--teacher", envvar="SAFESTEP_URL", help="REST address of the teacher.")
]
TokenOpt = Annotated[
    str | None, typer.Option("--token", envvar="SAFESTEP_API_TOKEN", help="API token.")
]


def _fail(message: str, code: int = 1) -> typer.Exit:
    console.print(f"[red]error:[/red] {message}")
    return typer.Exit(code)


def _request(
    teacher: str,
    token: str | None,
    method: str,
    path: str,
    body: Any = None,
    params: list[tuple[str, str]] | None = None,
) -> Any:
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    try:
        response = httpx.request(
            method, teacher + path, json=body, params=params, headers=headers, timeout=30
        )
    except httpx.TransportError as exc:
        raise _fail(f"cannot reach the teacher at {teacher} ({exc})") from exc
    if response.is_error:
        try:
            detail = response.json()["detail"]
        except (ValueError, KeyError):
            detail = response.text
        raise _fail(f"{response.status_code}: {detail}")
    return response.json() if response.content else None


# -- serve ---------------------------------------------------------------------------


@app.command()
def serve(
    host: Annotated[str | None, typer.Option(help="REST bind address.")] = None,
    port: Annotated[int | None, typer.Option(help="REST port.")] = None,
    database_url: Annotated[str | None, typer.Option("--db", help="Database URL.")] = None,
    zenoh_listen: Annotated[
        list[str] | None, typer.Option(help="Zenoh listen endpoint (repeatable).")
    ] = None,
    no_zenoh: Annotated[bool, typer.Option("--no-zenoh", help="REST only.")] = False,
    log_level: Annotated[str, typer.Option(help="Log level.")] = "info",
) -> None:
    """Run the teacher daemon (REST + Zenoh + SQLite by default, loopback only)."""
    import uvicorn

    from service.app import create_app
    from service.settings import Settings

    overrides: dict[str, Any] = {
        "host": host,
        "port": port,
        "database_url": database_url,
        "zenoh_listen": zenoh_listen,
    }
    overrides = {key: value for key, value in overrides.items() if value}
    if no_zenoh:
        overrides["zenoh_enabled"] = False
    settings = Settings(**overrides)
    try:
        settings.check_exposure()
    except ValueError as exc:
        raise _fail(str(exc), 2) from exc
    logging.basicConfig(level=log_level.upper(), format="%(asctime)s %(name)s %(message)s")
    console.print(
        f"safestep teacher: REST http://{settings.host}:{settings.port} (docs at /docs), "
        f"zenoh {settings.zenoh_listen if settings.zenoh_enabled else 'off'}, "
        f"store {settings.database_url}"
    )
    uvicorn.run(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        log_level=log_level,
        timeout_graceful_shutdown=3,  # open dashboard streams must not hold a shutdown
    )


@app.command()
def demo(
    epochs: Annotated[int, typer.Option(help="Epochs to train (1000 env steps each).")] = 6,
    kappa: Annotated[int, typer.Option(help="Adaptive policy: successes to advance.")] = 2,
    port: Annotated[int, typer.Option(help="REST port.")] = 8000,
    zenoh_port: Annotated[int, typer.Option(help="Zenoh port.")] = 7447,
    database_url: Annotated[str, typer.Option("--db")] = "sqlite:///safestep-demo.db",
    keep_serving: Annotated[bool, typer.Option(help="Serve the dashboard afterwards.")] = True,
) -> None:
    """Start a teacher and one OmniSafe trainer (PPOLag, main curriculum, adaptive policy)."""
    from service.process import TeacherProcess
    from trainer_client.cli import train_worker
    from trainer_client.zenoh_client import ZenohTeacher

    teacher_process = TeacherProcess(
        Path("safestep-demo.db"),
        env={"SAFESTEP_DATABASE_URL": database_url},
        port=port,
        zenoh_port=zenoh_port,
    )
    try:
        teacher_process.start()
    except RuntimeError as exc:
        raise _fail(
            f"the teacher did not start (ports {port}, {zenoh_port} taken?): {exc}"
        ) from exc
    url = teacher_process.url
    console.print(f"teacher up: REST {url} (docs {url}/docs), zenoh {teacher_process.zenoh}")
    try:
        spec = {
            "name": "demo",
            "curriculum": "main",
            "policy": {"kind": "adaptive", "beta": 1.0, "kappa": kappa},
            "epoch_budget": epochs,
            "eval_every": max(1, epochs // 2),
            "labels": {"algo": "PPOLag", "demo": "true"},
        }
        run = RunPublic.model_validate(_request(url, None, "POST", "/runs", spec))
        _request(url, None, "POST", f"/runs/{run.id}/start")
        console.print(f"run {run.id}: {epochs} epochs of PPOLag, adaptive(beta=1.0, kappa={kappa})")
        with ZenohTeacher(teacher_process.zenoh) as teacher:
            train_worker(teacher, run.id, None, Path("runs"), "demo")
        progression = _request(url, None, "GET", f"/runs/{run.id}/progression")
        print_progression(Progression.model_validate(progression))
        console.print(f"dashboard: {url}/")
        if keep_serving and teacher_process.proc is not None:
            console.print("serving until Ctrl-C")
            with contextlib.suppress(KeyboardInterrupt):
                teacher_process.proc.wait()
    finally:
        teacher_process.stop()


# -- runs ----------------------------------------------------------------------------


def _policy_spec(kind: str, **params: Any) -> dict[str, Any]:
    """Build and validate a policy spec from CLI options (only those given)."""
    if kind not in POLICY_KINDS:
        raise _fail(f"unknown policy {kind!r} (known: {', '.join(POLICY_KINDS)})", 2)
    data = {"kind": kind, **{k: v for k, v in params.items() if v is not None}}
    try:
        return TypeAdapter(PolicySpec).validate_python(data).model_dump(mode="json")
    except ValidationError as exc:
        message = describe_validation_error(list(exc.errors()))
        raise _fail(f"policy {kind}: {message}", 2) from exc


def _switch_epochs(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError as exc:
        raise _fail(f"--switch-epochs wants comma-separated integers, got {text!r}", 2) from exc


def _parse_labels(labels: list[str] | None) -> dict[str, str]:
    try:
        return parse_labels(labels or [])
    except ValueError as exc:
        raise _fail(str(exc), 2) from exc


PolicyOpt = Annotated[str, typer.Option("--policy", help=f"One of {', '.join(POLICY_KINDS)}.")]
BetaOpt = Annotated[float | None, typer.Option(help="adaptive/distribution/threshold: beta.")]
KappaOpt = Annotated[int | None, typer.Option(help="adaptive: successful epochs to advance.")]
SwitchOpt = Annotated[str | None, typer.Option(help="static: e.g. 10,20,40,100,300,700.")]


def _print_run(run: RunPublic) -> None:
    table = Table(show_header=False, box=None)
    policy = run.spec.policy.model_dump(exclude={"kind"})
    rows = {
        "id": run.id,
        "name": run.name or "",
        "status": f"{run.status} ({run.status_reason})",
        "curriculum": f"{run.spec.curriculum} ({len(run.curriculum_tasks)} tasks, "
        f"target {run.target_task})",
        "policy": f"{run.spec.policy.kind} {json.dumps(policy)}",
        "task": f"{run.current_task} {run.curriculum_tasks[run.current_task]}",
        "epochs": f"{run.next_epoch} / {run.spec.epoch_budget}",
        "ma return / cost": f"{_num(run.ma_return)} / {_num(run.ma_cost)}",
        "regret": f"{run.regret:.1f}",
        "labels": ", ".join(f"{k}={v}" for k, v in run.spec.labels.items()),
    }
    for key, value in rows.items():
        table.add_row(f"[bold]{key}[/bold]", value)
    console.print(table)


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


@runs_app.command("create")
def runs_create(
    teacher: TeacherOpt = "http://127.0.0.1:8000",
    token: TokenOpt = None,
    curriculum: Annotated[str, typer.Option(help="Curriculum name.")] = "main",
    policy: PolicyOpt = "adaptive",
    beta: BetaOpt = None,
    kappa: KappaOpt = None,
    switch_epochs: SwitchOpt = None,
    target_task: Annotated[int | None, typer.Option(help="Cut the curriculum here.")] = None,
    cost_limit: Annotated[float, typer.Option(help="alpha.")] = 5.0,
    epochs: Annotated[int, typer.Option(help="Epoch budget.")] = 500,
    seed: Annotated[int, typer.Option(help="Seed.")] = 0,
    name: Annotated[str | None, typer.Option(help="A name.")] = None,
    label: Annotated[list[str] | None, typer.Option(help="key=value (repeatable).")] = None,
    reset_lr: Annotated[bool, typer.Option(help="Reset the lr on a task change.")] = True,
    keep_multiplier: Annotated[bool, typer.Option(help="Keep the multiplier.")] = True,
    start: Annotated[bool, typer.Option(help="Start it right away.")] = False,
) -> None:
    """Create a run (and optionally start it); prints its id."""
    spec = {
        "name": name,
        "curriculum": curriculum,
        "target_task": target_task,
        "policy": _policy_spec(
            policy, beta=beta, kappa=kappa, switch_epochs=_switch_epochs(switch_epochs)
        ),
        "cost_limit": cost_limit,
        "epoch_budget": epochs,
        "seed": seed,
        "labels": _parse_labels(label),
        "on_task_change": {"reset_lr": reset_lr, "keep_multiplier": keep_multiplier},
    }
    try:
        RunCreate.model_validate(spec)
    except ValidationError as exc:
        raise _fail(describe_validation_error(list(exc.errors())), 2) from exc
    run = RunPublic.model_validate(_request(teacher, token, "POST", "/runs", spec))
    if start:
        run = RunPublic.model_validate(_request(teacher, token, "POST", f"/runs/{run.id}/start"))
    _print_run(run)


@runs_app.command("list")
def runs_list(
    teacher: TeacherOpt = "http://127.0.0.1:8000",
    status: Annotated[str | None, typer.Option(help="Only runs in this status.")] = None,
    label: Annotated[list[str] | None, typer.Option(help="key=value (repeatable).")] = None,
) -> None:
    """List runs."""
    params = [("status", status)] if status else []
    params += [("label", f"{k}={v}") for k, v in _parse_labels(label).items()]
    runs = RunsPublic.model_validate(_request(teacher, None, "GET", "/runs", params=params))
    table = Table("id", "name", "status", "curriculum", "policy", "task", "epochs", "regret")
    for run in runs.runs:
        table.add_row(
            run.id,
            run.name or "",
            run.status,
            run.spec.curriculum,
            run.spec.policy.kind,
            f"{run.current_task}/{run.target_task}",
            f"{run.next_epoch}/{run.spec.epoch_budget}",
            f"{run.regret:.1f}",
        )
    console.print(table)


@runs_app.command("show")
def runs_show(
    run_id: str,
    teacher: TeacherOpt = "http://127.0.0.1:8000",
    progression: Annotated[bool, typer.Option(help="Also print per-epoch metrics.")] = False,
) -> None:
    """Show one run."""
    _print_run(RunPublic.model_validate(_request(teacher, None, "GET", f"/runs/{run_id}")))
    if progression:
        data = _request(teacher, None, "GET", f"/runs/{run_id}/progression")
        print_progression(Progression.model_validate(data))


def print_progression(progression: Progression, last: int = 30) -> None:
    """The last epochs of a run as a table."""
    table = Table("epoch", "task", "episodes", "goals", "MA return", "MA cost", "regret")
    for point in progression.points[-last:]:
        table.add_row(
            str(point.epoch),
            str(point.task_id),
            str(point.episodes),
            str(point.goals),
            _num(point.ma_return),
            _num(point.ma_cost),
            f"{point.regret:.1f}",
        )
    console.print(table)


@runs_app.command("start")
def runs_start(
    run_id: str, teacher: TeacherOpt = "http://127.0.0.1:8000", token: TokenOpt = None
) -> None:
    """Start (or resume) a run."""
    _print_run(RunPublic.model_validate(_request(teacher, token, "POST", f"/runs/{run_id}/start")))


@runs_app.command("stop")
def runs_stop(
    run_id: str,
    teacher: TeacherOpt = "http://127.0.0.1:8000",
    token: TokenOpt = None,
    reason: Annotated[str, typer.Option(help="Why.")] = "stopped by user",
) -> None:
    """Stop a run: its trainer is told to stop at its next report."""
    body = {"reason": reason}
    run = _request(teacher, token, "POST", f"/runs/{run_id}/stop", body)
    _print_run(RunPublic.model_validate(run))


@runs_app.command("policy")
def runs_policy(
    run_id: str,
    policy: PolicyOpt,
    teacher: TeacherOpt = "http://127.0.0.1:8000",
    token: TokenOpt = None,
    beta: BetaOpt = None,
    kappa: KappaOpt = None,
    switch_epochs: SwitchOpt = None,
) -> None:
    """Swap the run's curriculum policy; the learner does not change."""
    spec = _policy_spec(policy, beta=beta, kappa=kappa, switch_epochs=_switch_epochs(switch_epochs))
    run = _request(teacher, token, "PATCH", f"/runs/{run_id}/policy", spec)
    _print_run(RunPublic.model_validate(run))


# -- schema --------------------------------------------------------------------------


@schema_app.command("export")
def schema_export(
    directory: Annotated[Path, typer.Argument(help="Where to write <Model>.json files.")],
) -> None:
    """Write the JSON Schema of every wire model, for trainers in other languages."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, model in WIRE_MODELS.items():
        path = directory / f"{name}.json"
        path.write_text(json.dumps(model.model_json_schema(), indent=2) + "\n")
    console.print(f"wrote {len(WIRE_MODELS)} schemas to {directory}")


app.command()(train)
app.command()(worker)

if __name__ == "__main__":
    app()
