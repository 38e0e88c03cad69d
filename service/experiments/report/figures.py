"""The thesis' figure types (SPEC 11), drawn with matplotlib from `ExperimentData`.

Each function returns a `Figure` (or None when the experiment has nothing to show for that
type) and draws from data only, so `describe.describe_figure` can read the drawn series
back for the JSON sidecar and the tests. Conventions, as in the thesis: mean over seeds with
a standard-error band, the cost limit dashed, task changes as grey vertical lines, seeds'
task progressions as transparent step lines.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from service.experiments.report.data import (
    EVAL_METRICS,
    TRAIN_METRICS,
    ExperimentData,
    RunData,
)
from service.experiments.report.stats import Curve, estimate, eval_curve, train_curve

TASK_CHANGE = "task-change"
COST_LIMIT = "cost-limit"
DIAGONAL = "diagonal"
REFERENCE = "reference"
MARKERS = "osD^vP*X"
CHANGE_STYLES = ["-", ":", "-."]
"""Line style of the grey task-change lines, per curriculum variant (in variant order)."""


def colors(data: ExperimentData) -> dict[str, str]:
    """One colour per variant, the baseline always the first."""
    palette = plt.get_cmap("tab10").colors
    return {v: matplotlib.colors.to_hex(palette[i % 10]) for i, v in enumerate(data.variants)}


def _band(ax: Axes, curve: Curve, color: str, label: str, marker: str | None = None) -> None:
    ax.plot(curve.x, curve.mean, color=color, label=label, lw=1.6, marker=marker, ms=3)
    ax.fill_between(
        curve.x, curve.mean - curve.se, curve.mean + curve.se, color=color, alpha=0.2, lw=0
    )


def _task_changes(ax: Axes, runs: list[RunData], ls: str = "-") -> None:
    """Grey verticals at every epoch some seed of these runs moved to another task."""
    epochs = sorted({epoch for run in runs for epoch, _ in run.task_changes})
    for epoch in epochs:
        ax.axvline(epoch, color="0.6", ls=ls, lw=0.8, alpha=0.6, zorder=0, gid=TASK_CHANGE)


def _curves(
    data: ExperimentData, algo: str, metrics: dict[str, str], evaluation: bool
) -> Figure | None:
    if not data.select(algo=algo):
        return None
    palette = colors(data)
    rows = len(data.targets)
    fig, axes = plt.subplots(
        rows, len(metrics), figsize=(4.2 * len(metrics), 3.0 * rows), squeeze=False
    )
    kind = "Evaluation" if evaluation else "Training"
    fig.suptitle(f"{data.name}: {kind.lower()} curves of {algo} (mean ± SE over seeds)")
    for row, target in enumerate(data.targets):
        for col, (metric, title) in enumerate(metrics.items()):
            ax = axes[row][col]
            ax.set_title(f"target task {target}: {title}", fontsize=10)
            ax.set_xlabel("epoch")
            ax.set_ylabel(title)
            for variant in data.variants:
                runs = data.select(target, algo, variant)
                if not runs:
                    continue
                curve = eval_curve(runs, metric) if evaluation else train_curve(runs, metric)
                if len(curve.x):
                    marker = "o" if evaluation else None
                    _band(ax, curve, palette[variant], variant, marker)
                if variant != data.baseline:
                    _task_changes(ax, runs, CHANGE_STYLES[data.curricula.index(variant) % 3])
            if metric in {"ma_cost", "mean_cost"}:
                limit = ax.axhline(
                    data.cost_limit,
                    color="black",
                    ls="--",
                    lw=1,
                    label="cost limit",
                    gid=COST_LIMIT,
                )
                ax.legend(handles=[limit], fontsize=8, loc="upper right")
            ax.set_xlim(0, _budget(data, target))
            ax.grid(alpha=0.2)
        axes[row][0].legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def training_curves(data: ExperimentData, algo: str) -> Figure | None:
    """Figure 6.7 / 6.10 / 6.11: MA return, MA cost, regret per variant; rows = targets."""
    return _curves(data, algo, TRAIN_METRICS, evaluation=False)


def evaluation_curves(data: ExperimentData, algo: str) -> Figure | None:
    """Appendix B.2: the deterministic evaluations on the target task, same layout."""
    if not any(r.progression.evaluations for r in data.select(algo=algo)):
        return None
    return _curves(data, algo, EVAL_METRICS, evaluation=True)


def task_progression(data: ExperimentData, algo: str) -> Figure | None:
    """Figure B.15: each seed's task per epoch as a transparent step line (overlaps darken)."""
    curricula = [v for v in data.curricula if data.select(algo=algo, variant=v)]
    if not curricula:
        return None
    palette = colors(data)
    rows = len(data.targets)
    fig, axes = plt.subplots(
        rows, len(curricula), figsize=(4.5 * len(curricula), 2.8 * rows), squeeze=False
    )
    fig.suptitle(f"{data.name}: task progression of {algo}, one line per seed")
    for row, target in enumerate(data.targets):
        for col, variant in enumerate(curricula):
            ax = axes[row][col]
            runs = data.select(target, algo, variant)
            reached = ", ".join(
                "-" if r.target_reached_at is None else str(r.target_reached_at) for r in runs
            )
            ax.set_title(f"{variant}, target {target}: reached at {reached}", fontsize=9)
            for run in runs:
                epochs, tasks = run.series("task_id")
                ax.step(
                    epochs,
                    tasks,
                    where="post",
                    color=palette[variant],
                    alpha=0.45,
                    lw=2,
                    label=f"seed {run.seed}",
                )
            ax.axhline(target, color="black", ls=":", lw=0.8, gid="target")
            ax.set_xlim(0, _budget(data, target))
            ax.set_yticks(range(target + 1))
            ax.set_ylim(-0.3, target + 0.3)
            ax.set_xlabel("epoch")
            ax.set_ylabel("task")
            ax.grid(alpha=0.2)
    fig.tight_layout()
    return fig


def _budget(data: ExperimentData, target: int) -> int:
    return max(r.budget for r in data.select(target=target))


def _final(runs: list[RunData], metric: str) -> float | None:
    return estimate([r.final(metric) for r in runs]).mean


def baseline_scatter(data: ExperimentData) -> Figure | None:
    """Figure 6.5: final return, cost, regret of baseline (x) vs each curriculum (y).

    One marker per algorithm, one colour per curriculum variant, the diagonal, and the
    reference algorithms' (PPO's) baseline values as horizontal and vertical lines.
    """
    if not data.curricula or not data.select(variant=data.baseline):
        return None
    palette = colors(data)
    rows = len(data.targets)
    fig, axes = plt.subplots(rows, 3, figsize=(12.5, 3.9 * rows), squeeze=False)
    fig.suptitle(f"{data.name}: baseline vs curriculum at the end of training (mean of seeds)")
    for row, target in enumerate(data.targets):
        for col, (metric, title) in enumerate(TRAIN_METRICS.items()):
            ax = axes[row][col]
            values: list[float] = []
            for i, algo in enumerate(data.algorithms):
                x = _final(data.select(target, algo, data.baseline), metric)
                for variant in data.curricula:
                    y = _final(data.select(target, algo, variant), metric)
                    if x is None or y is None:
                        continue
                    ax.scatter(
                        [x],
                        [y],
                        color=palette[variant],
                        marker=MARKERS[i % len(MARKERS)],
                        s=50,
                        label=f"{algo} {variant}",
                        zorder=3,
                    )
                    values += [x, y]
            for ref in data.reference_algorithms:
                value = _final(data.select(target, ref, data.baseline), metric)
                if value is None:
                    continue
                ax.axvline(value, color="0.3", ls="-.", lw=1, label=ref, gid=REFERENCE)
                ax.axhline(value, color="0.3", ls="-.", lw=1, gid=REFERENCE)
                values.append(value)
            if values:
                low, high = min(values), max(values)
                pad = 0.1 * (high - low) or 1.0
                ax.plot(
                    [low - pad, high + pad],
                    [low - pad, high + pad],
                    color="0.5",
                    ls="--",
                    lw=1,
                    gid=DIAGONAL,
                )
            ax.set_title(f"target task {target}: final {title}", fontsize=10)
            ax.set_xlabel(f"baseline {title}")
            ax.set_ylabel(f"curriculum {title}")
            ax.grid(alpha=0.2)
        axes[row][0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def radar_charts(data: ExperimentData) -> Figure | None:
    """Figure 6.6 / 6.13: per target task and metric, one polygon per variant.

    The axes are the algorithms, as in the thesis; with fewer than three algorithms a
    polygon needs other axes, so then there is one chart per metric with the target tasks
    as axes. Reference algorithms (PPO) are drawn dashed. Needs several targets.
    """
    if len(data.targets) < 2:
        return None
    by_algorithm = len(data.algorithms) >= 3
    columns = data.targets if by_algorithm else [None]
    metrics = list(TRAIN_METRICS.items())
    fig, axes = plt.subplots(
        len(metrics),
        len(columns),
        figsize=(3.6 * len(columns), 3.6 * len(metrics)),
        subplot_kw={"projection": "polar"},
        squeeze=False,
    )
    fig.suptitle(f"{data.name}: final training performance per target task")
    palette = colors(data)
    for row, (metric, title) in enumerate(metrics):
        for col, target in enumerate(columns):
            ax = axes[row][col]
            spokes = data.algorithms if by_algorithm else [f"task {t}" for t in data.targets]
            angles = np.linspace(0, 2 * np.pi, len(spokes), endpoint=False)
            for variant in data.variants:
                if by_algorithm:
                    values = [_final(data.select(target, a, variant), metric) for a in spokes]
                else:
                    values = [
                        _final(data.select(t, data.algorithms[0], variant), metric)
                        for t in data.targets
                    ]
                _polygon(ax, angles, values, palette[variant], variant, "-")
            for ref in data.reference_algorithms:
                targets = [target] * len(spokes) if by_algorithm else data.targets
                values = [_final(data.select(t, ref, data.baseline), metric) for t in targets]
                _polygon(ax, angles, values, "0.3", ref, "--")
            ax.set_xticks(angles)
            ax.set_xticklabels(spokes, fontsize=8)
            where = f"target task {target}" if by_algorithm else data.algorithms[0]
            ax.set_title(f"{where}: {title}", fontsize=10, pad=14)
        axes[row][-1].legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.35, 1.1))
    fig.tight_layout()
    return fig


def _polygon(
    ax: Axes, angles: np.ndarray, values: list[float | None], color: str, label: str, ls: str
) -> None:
    if any(v is None for v in values):
        return
    closed = [*values, values[0]]
    theta = [*angles, angles[0]]
    ax.plot(theta, closed, color=color, ls=ls, lw=1.5, label=label, marker="o", ms=3)
    ax.fill(theta, closed, color=color, alpha=0.08)
