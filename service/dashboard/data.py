"""The dashboard's read models, built from what the core stores and computes.

Every number here comes from `TeacherService` (`list_runs`, `progression`, `curriculum`):
the core's per-epoch metrics are the source, this module only selects, thins and
aggregates them for drawing. It never computes a training metric itself.
"""

import math
from collections import defaultdict
from collections.abc import Callable, Sequence
from typing import Any

from schemas import (
    AdaptivePolicySpec,
    BaselinePolicySpec,
    CurriculumSpec,
    DistributionPolicySpec,
    Progression,
    RunPublic,
    RunStatus,
    StaticPolicySpec,
    ThresholdPolicySpec,
)
from schemas.dashboard import (
    Band,
    CompareGroup,
    CompareView,
    Competence,
    DashboardConfig,
    EvaluationSeries,
    Final,
    RunRow,
    RunsOverview,
    RunView,
    SeedProgression,
    Series,
    TaskCard,
    TaskChange,
)
from schemas.policy import POLICY_KINDS
from service.dashboard.columns import ColumnCache, RunColumns, read_columns
from service.dashboard.downsample import (
    DEFAULT_MAX_POINTS,
    change_indices,
    pick_indices,
    step_points,
)
from service.dashboard.pictures import task_svg
from service.errors import InvalidInput, UnknownCurriculum, UnknownTask
from service.teacher import TeacherService

MAX_TASK_CHANGE_LINES = 100
"""More task changes than this (a policy sampling every epoch) are not drawn as lines."""

_SPECS = (
    BaselinePolicySpec,
    StaticPolicySpec,
    AdaptivePolicySpec,
    DistributionPolicySpec,
    ThresholdPolicySpec,
)


def config(token_required: bool) -> DashboardConfig:
    return DashboardConfig(
        token_required=token_required,
        statuses=list(RunStatus),
        policy_kinds=list(POLICY_KINDS),
        policy_defaults={spec().kind: spec().model_dump(mode="json") for spec in _SPECS},
    )


# -- runs page ------------------------------------------------------------------------


def runs_overview(
    teacher: TeacherService,
    status: RunStatus | None = None,
    labels: dict[str, str] | None = None,
) -> RunsOverview:
    """Every run (optionally filtered) as a table row, newest first."""
    runs = teacher.list_runs(status, labels).runs
    rows = [_row(run) for run in sorted(runs, key=lambda r: r.created_at, reverse=True)]
    seen: dict[str, set[str]] = defaultdict(set)
    for run in runs:
        for key, value in run.spec.labels.items():
            seen[key].add(value)
    return RunsOverview(
        runs=rows,
        count=len(rows),
        labels={key: sorted(values) for key, values in sorted(seen.items())},
    )


def _row(run: RunPublic) -> RunRow:
    return RunRow(
        id=run.id,
        name=run.name,
        status=run.status,
        status_reason=run.status_reason,
        curriculum=run.spec.curriculum,
        policy=run.spec.policy.kind,
        algorithm=run.spec.labels.get("algo"),
        labels=run.spec.labels,
        seed=run.spec.seed,
        current_task=run.current_task,
        current_task_name=_task_name(run, run.current_task),
        target_task=run.target_task,
        epochs_done=run.next_epoch,
        epoch_budget=run.spec.epoch_budget,
        ma_return=_round(run.ma_return),
        ma_cost=_round(run.ma_cost),
        cost_limit=run.spec.cost_limit,
        regret=_round(run.regret) or 0.0,
        last_report_at=run.last_report_at,
        holder=run.holder,
        heartbeat_at=run.heartbeat_at,
        created_at=run.created_at,
    )


# -- run page -------------------------------------------------------------------------


def run_view(teacher: TeacherService, run_id: str, max_points: int = DEFAULT_MAX_POINTS) -> RunView:
    """One run's history thinned to about `max_points` per series, plus its tasks."""
    run = teacher.get_run(run_id)
    progression = teacher.progression(run_id)
    points = progression.points
    tasks = [p.task_id for p in points]
    ma_cost = [p.ma_cost for p in points]
    picked = pick_indices(len(points), max_points, change_indices(tasks), ma_cost)
    series = Series(
        epochs=[points[i].epoch for i in picked],
        task=[tasks[i] for i in picked],
        ma_return=[_round(points[i].ma_return) for i in picked],
        ma_cost=[_round(ma_cost[i]) for i in picked],
        regret=[_round(points[i].regret) or 0.0 for i in picked],
        total_points=len(points),
    )
    changes = _task_changes(progression)
    return RunView(
        run=run,
        cost_limit=progression.cost_limit,
        series=series,
        evaluations=_evaluations(progression, max_points),
        task_changes=changes[:MAX_TASK_CHANGE_LINES],
        task_changes_truncated=len(changes) > MAX_TASK_CHANGE_LINES,
        competence=_competence(run, teacher.competence(run_id)),
        tasks=_task_cards(teacher, run),
    )


def _evaluations(progression: Progression, max_points: int) -> EvaluationSeries:
    evaluations = progression.evaluations
    costs = [e.mean_cost for e in evaluations]
    picked = pick_indices(len(evaluations), max_points, guide=costs)
    return EvaluationSeries(
        epochs=[evaluations[i].epoch for i in picked],
        mean_return=[_round(evaluations[i].mean_return) or 0.0 for i in picked],
        mean_cost=[_round(costs[i]) or 0.0 for i in picked],
        goal_rate=[_round(evaluations[i].goal_rate) or 0.0 for i in picked],
        total_points=len(evaluations),
    )


def _task_changes(progression: Progression) -> list[TaskChange]:
    return [
        TaskChange(epoch=t.epoch, before=int(t.before), after=int(t.after), reason=t.reason)
        for t in progression.transitions
        if t.kind == "task"
    ]


def _competence(run: RunPublic, state: dict[str, Any]) -> Competence:
    """The policy's description of its current state (fresh right after a swap)."""
    kind = run.spec.policy.kind
    num_tasks = len(run.curriculum_tasks)
    task = int(state.get("task_id", run.current_task))
    probs = state.get("probs")
    if isinstance(probs, list):
        distribution = [float(p) for p in probs] + [0.0] * (num_tasks - len(probs))
    else:
        distribution = _dirac(task, num_tasks)
    successes, needed = state.get("successes"), None
    if kind == "adaptive":
        needed = state.get("kappa")
    elif kind == "distribution":
        needed = getattr(run.spec.policy, "successes_to_shift", None)
    return Competence(
        policy=kind,
        task_id=task,
        distribution=[round(p, 4) for p in distribution],
        successes=successes,
        needed=needed,
        epochs_on_task=state.get("epochs_on_task"),
        summary=_describe(kind, state, run, task),
        state=state,
    )


def _describe(kind: str, state: dict[str, Any], run: RunPublic, task: int) -> str:
    """One line per policy kind, from the fields its `describe()` provides."""
    where = f"task {task}" + (" (target)" if task == run.target_task else "")
    if kind == "adaptive":
        return f"{state.get('successes')}/{state.get('kappa')} successful epochs on {where}"
    if kind == "static":
        upcoming = [e for e in state.get("switch_epochs", []) if e >= run.next_epoch]
        return f"on {where}; " + (
            f"next switch at epoch {upcoming[0]}" if upcoming else "schedule done"
        )
    if kind == "distribution":
        mean, mass = state.get("mean_task", 0.0), state.get("target_mass", 0.0)
        return f"mean task {mean:.2f}, {mass:.0%} of the mass on the target"
    if kind == "threshold":
        spread = state.get("spread")
        shown = "n/a" if spread is None else f"{spread:.3g}"
        return f"{state.get('metric')} spread {shown} vs threshold {state.get('threshold')}"
    return f"on {where}"


def _task_cards(teacher: TeacherService, run: RunPublic) -> list[TaskCard]:
    spec = _run_curriculum(teacher, run)
    cards = []
    for task_id, name in enumerate(run.curriculum_tasks):
        task = spec.tasks[task_id] if spec is not None else None
        layout = task.layout if task is not None else None
        cards.append(
            TaskCard(
                id=task_id,
                name=name,
                description=task.description if task is not None else "",
                has_layout=layout is not None,
                picture=picture_url(run.spec.curriculum, task_id) if layout else None,
                hazards=len(layout.hazards) if layout else 0,
                is_target=task_id == run.target_task,
            )
        )
    return cards


def _run_curriculum(teacher: TeacherService, run: RunPublic) -> CurriculumSpec | None:
    """The curriculum as known now, if it still matches the run's task names."""
    try:
        spec = teacher.curriculum(run.spec.curriculum)
    except UnknownCurriculum:
        return None
    names = [task.name for task in spec.tasks[: len(run.curriculum_tasks)]]
    return spec if names == run.curriculum_tasks else None


# -- task pictures --------------------------------------------------------------------


def picture_url(curriculum: str, task_id: int) -> str:
    return f"/dashboard/api/curricula/{curriculum}/tasks/{task_id}.svg"


def task_picture(teacher: TeacherService, curriculum: str, task_id: int) -> str:
    spec = teacher.curriculum(curriculum)
    if not 0 <= task_id < len(spec.tasks):
        raise UnknownTask(f"task {task_id} is not a task of {curriculum!r}")
    return task_svg(spec.tasks[task_id], is_target=task_id == spec.target)


# -- compare page ---------------------------------------------------------------------


def group_key(group_by: str) -> Callable[[RunPublic], str | None]:
    """`policy`, `curriculum` or `label:KEY` (runs without the label are left out)."""
    if group_by == "policy":
        return lambda run: run.spec.policy.kind
    if group_by == "curriculum":
        return lambda run: run.spec.curriculum
    if group_by.startswith("label:") and len(group_by) > len("label:"):
        key = group_by.removeprefix("label:")
        return lambda run: run.spec.labels.get(key)
    raise InvalidInput(f"group_by {group_by!r}: use policy, curriculum or label:KEY")


def compare(
    teacher: TeacherService,
    group_by: str = "policy",
    status: RunStatus | None = None,
    labels: dict[str, str] | None = None,
    max_points: int = DEFAULT_MAX_POINTS,
    cache: ColumnCache | None = None,
) -> CompareView:
    """Runs grouped by `group_by`: mean curves with standard errors and final values.

    With a `cache`, runs already compared are not read again (see `columns.py`).
    """
    key_of = group_key(group_by)
    grouped: dict[str, list[RunPublic]] = defaultdict(list)
    for run in teacher.list_runs(status, labels).runs:
        key = key_of(run)
        if key is not None:
            grouped[key].append(run)
    order = {kind: index for index, kind in enumerate(POLICY_KINDS)}
    keys = sorted(grouped, key=lambda k: (order.get(k, len(order)), k))
    groups, longest = [], 0
    for key in keys:
        runs = sorted(grouped[key], key=lambda r: (r.spec.seed, r.id))
        columns = [cache.columns(r) if cache else read_columns(teacher, r.id) for r in runs]
        groups.append(_group(key, runs, columns, max_points))
        longest = max([longest, *(len(c.task) for c in columns)])
    limits = {run.spec.cost_limit for runs in grouped.values() for run in runs}
    return CompareView(
        group_by=group_by,
        cost_limit=limits.pop() if len(limits) == 1 else None,
        groups=groups,
        total_points=longest,
    )


def _group(
    key: str, runs: list[RunPublic], columns: list[RunColumns], max_points: int
) -> CompareGroup:
    length = max((len(c.task) for c in columns), default=0)
    mean_cost, se_cost, counted = _band([c.ma_cost for c in columns], length)
    mean_return, se_return, _ = _band([c.ma_return for c in columns], length)
    mean_regret, se_regret, _ = _band([c.regret for c in columns], length)
    common = _common_changes([c.task for c in columns])
    keep = [i for epoch in common for i in (epoch - 1, epoch)]
    picked = pick_indices(length, max_points, keep, mean_cost)

    def thin(values: Sequence[float | None]) -> list[float | None]:
        return [_round(values[i]) for i in picked]

    progressions = []
    for run, column in zip(runs, columns, strict=True):
        steps = step_points(column.task, max_points // 4)
        progressions.append(
            SeedProgression(
                run_id=run.id,
                name=run.name,
                seed=run.spec.seed,
                epochs=steps,
                task=[column.task[i] for i in steps],
            )
        )
    return CompareGroup(
        key=key,
        run_ids=[run.id for run in runs],
        epochs=list(picked),
        runs_counted=[counted[i] for i in picked],
        ma_return=Band(mean=thin(mean_return), stderr=thin(se_return)),
        ma_cost=Band(mean=thin(mean_cost), stderr=thin(se_cost)),
        regret=Band(mean=thin(mean_regret), stderr=thin(se_regret)),
        task_changes=common,
        progressions=progressions,
        final_return=_final([_last(c.ma_return) for c in columns]),
        final_cost=_final([_last(c.ma_cost) for c in columns]),
        final_regret=_final([_last(c.regret) for c in columns]),
        final_eval_return=_final([c.eval_return for c in columns]),
        final_eval_cost=_final([c.eval_cost for c in columns]),
    )


def _band(
    series: list[Sequence[float]], length: int
) -> tuple[list[float | None], list[float | None], list[int]]:
    """Per epoch: mean, standard error of the mean, and how many runs had a value."""
    means: list[float | None] = []
    errors: list[float | None] = []
    counts: list[int] = []
    for epoch in range(length):
        values = [s[epoch] for s in series if epoch < len(s) and not math.isnan(s[epoch])]
        mean, error = _mean_se(values)
        means.append(mean)
        errors.append(error)
        counts.append(len(values))
    return means, errors, counts


def _mean_se(values: list[float]) -> tuple[float | None, float | None]:
    n = len(values)
    if n == 0:
        return None, None
    mean = sum(values) / n
    if n < 2:
        return mean, None
    variance = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(variance / n)


def _final(values: list[float | None]) -> Final:
    present = [v for v in values if v is not None]
    mean, error = _mean_se(present)
    return Final(mean=_round(mean), stderr=_round(error), n=len(present))


def _common_changes(tasks: list[Sequence[int]]) -> list[int]:
    """Epochs (first epoch on the new task) at which every run of a group changed task."""
    sets = [{i for i in range(1, len(t)) if t[i] != t[i - 1]} for t in tasks]
    if not sets:
        return []
    common = sorted(set.intersection(*sets))
    return common if len(common) <= MAX_TASK_CHANGE_LINES else []


# -- helpers --------------------------------------------------------------------------


def _last(values: Sequence[float]) -> float | None:
    """The last value that is not NaN."""
    return next((v for v in reversed(values) if not math.isnan(v)), None)


def _round(value: float | None) -> float | None:
    """Four decimals: plenty for a chart, and it halves the payload of long series."""
    return None if value is None else round(value, 4)


def _dirac(task: int, num_tasks: int) -> list[float]:
    return [1.0 if i == task else 0.0 for i in range(num_tasks)]


def _task_name(run: RunPublic, task: int) -> str:
    names = run.curriculum_tasks
    return names[task] if 0 <= task < len(names) else str(task)
