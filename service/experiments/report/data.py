"""The report's input: every run of an experiment with its stored progression.

All numbers come from the teacher (`GET /runs?label=experiment=NAME` and
`GET /runs/{id}/progression`): the per-epoch MA-100 return and cost and the cumulative
regret are the teacher's own, so the report, the dashboard and the trainer agree.
"""

import itertools
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from typing import TypeVar

import numpy as np

from schemas import Progression, RunPublic
from service.experiments.client import TeacherApi
from service.experiments.plan import describe_policy, describe_task_change, key_of
from service.experiments.spec import ExperimentSpec

TRAIN_METRICS = {"ma_return": "MA return", "ma_cost": "MA cost", "regret": "regret"}
T = TypeVar("T")
EVAL_METRICS = {"mean_return": "eval return", "mean_cost": "eval cost", "goal_rate": "eval goals"}


@dataclass(frozen=True)
class RunData:
    """One run: its labels' grid cell, its public state and its progression."""

    run: RunPublic
    progression: Progression
    variant: str
    algo: str
    target: int
    seed: int

    @property
    def epochs_done(self) -> int:
        return len(self.progression.points)

    @property
    def budget(self) -> int:
        return self.run.spec.epoch_budget

    @property
    def cost_limit(self) -> float:
        return self.progression.cost_limit

    def series(self, metric: str) -> tuple[np.ndarray, np.ndarray]:
        """(epochs, values) of a per-epoch metric (ma_return, ma_cost, regret, task_id)."""
        points = self.progression.points
        epochs = np.array([p.epoch for p in points], dtype=float)
        values = np.array(
            [np.nan if getattr(p, metric) is None else getattr(p, metric) for p in points],
            dtype=float,
        )
        return epochs, values

    def eval_series(self, metric: str) -> tuple[np.ndarray, np.ndarray]:
        """(epoch after which it ran, value) of an evaluation metric."""
        evaluations = self.progression.evaluations
        epochs = np.array([e.epoch for e in evaluations], dtype=float)
        return epochs, np.array([getattr(e, metric) for e in evaluations], dtype=float)

    def final(self, metric: str) -> float | None:
        """The metric after the last recorded epoch (thesis 6.3.1: 'at the end of training')."""
        for point in reversed(self.progression.points):
            value = getattr(point, metric)
            if value is not None:
                return float(value)
        return None

    def final_eval(self, metric: str) -> float | None:
        evaluations = self.progression.evaluations
        return float(getattr(evaluations[-1], metric)) if evaluations else None

    @cached_property
    def task_changes(self) -> list[tuple[int, int]]:
        """(epoch, new task) for every epoch trained on another task than the one before."""
        changes = []
        points = self.progression.points
        for before, after in itertools.pairwise(points):
            if after.task_id != before.task_id:
                changes.append((after.epoch, after.task_id))
        return changes

    @property
    def target_reached_at(self) -> int | None:
        """The first epoch trained on the target task (None: not reached yet)."""
        for point in self.progression.points:
            if point.task_id == self.target:
                return point.epoch
        return None


@dataclass(frozen=True)
class ExperimentData:
    """An experiment's runs, plus the order and descriptions the report shows them in."""

    name: str
    runs: list[RunData]
    variants: list[str]
    algorithms: list[str]
    reference_algorithms: list[str]
    targets: list[int]
    baseline: str
    policies: dict[tuple[str, int], str]
    """(variant, target) -> policy description, e.g. 'static, switches at 5, 10, 20'."""
    task_change: dict[str, str]

    def select(
        self, target: int | None = None, algo: str | None = None, variant: str | None = None
    ) -> list[RunData]:
        return [
            r
            for r in self.runs
            if (target is None or r.target == target)
            and (algo is None or r.algo == algo)
            and (variant is None or r.variant == variant)
        ]

    @property
    def curricula(self) -> list[str]:
        """The variants other than the baseline."""
        return [v for v in self.variants if v != self.baseline]

    @property
    def cost_limit(self) -> float:
        return self.runs[0].cost_limit

    @property
    def in_progress(self) -> bool:
        return any(r.epochs_done < r.budget for r in self.runs)


def load_experiment(
    api: TeacherApi, name: str, spec: ExperimentSpec | None = None
) -> ExperimentData:
    """Fetch the experiment's runs and progressions; raise LookupError if it has none."""
    runs = []
    for run in api.experiment_runs(name):
        key = key_of(run.spec.labels)
        if key is None:
            continue
        variant, algo, target, seed = key
        runs.append(RunData(run, api.progression(run.id), variant, algo, target, seed))
    if not runs:
        raise LookupError(f"the teacher at {api.url} has no runs labelled experiment={name}")
    runs.sort(key=lambda r: (r.target, r.algo, r.seed, r.run.created_at))
    return _arrange(name, runs, spec)


def _arrange(name: str, runs: list[RunData], spec: ExperimentSpec | None) -> ExperimentData:
    baseline = spec.baseline_variant if spec else "baseline"
    seen_variants = _unique(r.variant for r in sorted(runs, key=lambda r: r.run.created_at))
    if spec is not None:
        order = [v.name for v in spec.all_variants()]
        seen_variants = [v for v in order if v in seen_variants] + [
            v for v in seen_variants if v not in order
        ]
    elif baseline in seen_variants:
        seen_variants = [baseline] + [v for v in seen_variants if v != baseline]
    algos = _unique(r.algo for r in sorted(runs, key=lambda r: r.run.created_at))
    if spec is not None:
        order = spec.algorithms + spec.reference_algorithms
        algos = [a for a in order if a in algos] + [a for a in algos if a not in order]
    reference = [a for a in algos if {r.variant for r in runs if r.algo == a} == {baseline}]
    if spec is not None:
        reference = [a for a in algos if a in spec.reference_algorithms] or reference
    if len(reference) == len(algos):  # only baselines: nothing is a mere reference
        reference = []
    return ExperimentData(
        name=name,
        runs=runs,
        variants=seen_variants,
        algorithms=[a for a in algos if a not in reference],
        reference_algorithms=reference,
        targets=sorted({r.target for r in runs}),
        baseline=baseline,
        policies={(r.variant, r.target): describe_policy(r.run.spec) for r in runs},
        task_change={r.variant: describe_task_change(r.run.spec) for r in runs},
    )


def _unique(values: Iterable[T]) -> list[T]:
    seen: list[T] = []
    for value in values:
        if value not in seen:
            seen.append(value)
    return seen
