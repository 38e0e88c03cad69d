"""The results table: final return, cost and regret per variant, mean ± SE over seeds.

"Final" follows the thesis (6.3.1, Figure 6.5): return and cost are the MA-100 values
after the last epoch of each seed, regret is each seed's cumulative regret; then the mean
over seeds. For runs still in progress "last" means the last epoch recorded so far.
"""

import csv
import io
from dataclasses import dataclass

from service.experiments.report.data import ExperimentData, RunData
from service.experiments.report.stats import Estimate, estimate


@dataclass(frozen=True)
class Row:
    """One (target, algorithm, variant) cell of the experiment."""

    target: int
    algo: str
    variant: str
    policy: str
    task_change: str
    runs: list[RunData]
    ret: Estimate
    cost: Estimate
    regret: Estimate
    eval_return: Estimate
    eval_cost: Estimate
    regret_vs_baseline: float | None

    @property
    def epochs_done(self) -> int:
        """Epochs recorded, summed over seeds (equal to `budget` when all are finished)."""
        return sum(r.epochs_done for r in self.runs)

    @property
    def budget(self) -> int:
        """Epochs planned, summed over seeds."""
        return sum(r.budget for r in self.runs)

    @property
    def reached(self) -> list[int | None]:
        """Per seed, the first epoch on the target task."""
        return [r.target_reached_at for r in self.runs]


def rows(data: ExperimentData) -> list[Row]:
    """Every cell, in report order: targets, then algorithms (references last), variants."""
    table = []
    for target in data.targets:
        for algo in data.algorithms + data.reference_algorithms:
            baseline_regret = estimate(
                [r.final("regret") for r in data.select(target, algo, data.baseline)]
            ).mean
            for variant in data.variants:
                runs = data.select(target, algo, variant)
                if not runs:
                    continue
                regret = estimate([r.final("regret") for r in runs])
                ratio = (
                    regret.mean / baseline_regret
                    if regret.mean is not None and baseline_regret
                    else None
                )
                table.append(
                    Row(
                        target=target,
                        algo=algo,
                        variant=variant,
                        policy=data.policies[(variant, target)],
                        task_change=data.task_change[variant],
                        runs=runs,
                        ret=estimate([r.final("ma_return") for r in runs]),
                        cost=estimate([r.final("ma_cost") for r in runs]),
                        regret=regret,
                        eval_return=estimate([r.final_eval("mean_return") for r in runs]),
                        eval_cost=estimate([r.final_eval("mean_cost") for r in runs]),
                        regret_vs_baseline=ratio,
                    )
                )
    return table


CSV_COLUMNS = [
    "target",
    "algorithm",
    "variant",
    "policy",
    "task_change",
    "seeds",
    "epochs_done",
    "epochs_planned",
    "return_mean",
    "return_se",
    "cost_mean",
    "cost_se",
    "regret_mean",
    "regret_se",
    "regret_vs_baseline",
    "eval_return_mean",
    "eval_return_se",
    "eval_cost_mean",
    "eval_cost_se",
    "target_reached",
    "target_reached_at",
]


def to_csv(table: list[Row]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in table:
        writer.writerow(
            [
                row.target,
                row.algo,
                row.variant,
                row.policy,
                row.task_change,
                len(row.runs),
                row.epochs_done,
                row.budget,
                *_pair(row.ret),
                *_pair(row.cost),
                *_pair(row.regret),
                _num(row.regret_vs_baseline),
                *_pair(row.eval_return),
                *_pair(row.eval_cost),
                sum(e is not None for e in row.reached),
                ";".join("" if e is None else str(e) for e in row.reached),
            ]
        )
    return out.getvalue()


def _pair(value: Estimate) -> tuple[str, str]:
    return _num(value.mean), _num(value.se)


def _num(value: float | None) -> str:
    return "" if value is None else repr(float(value))


DISPLAY_COLUMNS = [
    "target",
    "algorithm",
    "variant",
    "seeds",
    "epochs",
    "MA return",
    "MA cost",
    "regret",
    "regret / baseline",
    "eval return",
    "eval cost",
    "target reached at (per seed)",
]
"""The human table's columns (Markdown and HTML alike)."""


def display_cells(row: Row) -> list[str]:
    """One row of the human table, formatted (mean ± standard error)."""
    ratio = "-" if row.regret_vs_baseline is None else f"{row.regret_vs_baseline:.2f}"
    return [
        str(row.target),
        row.algo,
        row.variant,
        str(len(row.runs)),
        f"{row.epochs_done}/{row.budget}",
        row.ret.text(),
        row.cost.text(),
        row.regret.text(0),
        ratio,
        row.eval_return.text(),
        row.eval_cost.text(),
        ", ".join("-" if e is None else str(e) for e in row.reached),
    ]


def to_markdown(table: list[Row]) -> str:
    lines = ["| " + " | ".join(DISPLAY_COLUMNS) + " |", "|" + "---|" * len(DISPLAY_COLUMNS)]
    lines += ["| " + " | ".join(display_cells(row)) + " |" for row in table]
    return "\n".join(lines) + "\n"


def runs_csv(data: ExperimentData) -> str:
    """One line per run: what the table's means are taken over."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(
        [
            "run_id",
            "target",
            "algorithm",
            "variant",
            "seed",
            "status",
            "epochs_done",
            "epoch_budget",
            "final_ma_return",
            "final_ma_cost",
            "final_regret",
            "final_eval_return",
            "final_eval_cost",
            "target_reached_at",
        ]
    )
    for r in data.runs:
        writer.writerow(
            [
                r.run.id,
                r.target,
                r.algo,
                r.variant,
                r.seed,
                r.run.status,
                r.epochs_done,
                r.budget,
                _num(r.final("ma_return")),
                _num(r.final("ma_cost")),
                _num(r.final("regret")),
                _num(r.final_eval("mean_return")),
                _num(r.final_eval("mean_cost")),
                "" if r.target_reached_at is None else r.target_reached_at,
            ]
        )
    return out.getvalue()
