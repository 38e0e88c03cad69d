"""The experiment report: HTML page, PNG figures, CSV/Markdown tables, a JSON of the series.

`build_report` can run at any time, also while runs are in progress: it only reads the
teacher's stored progressions.
"""

import json
from dataclasses import dataclass
from pathlib import Path

from service.experiments.client import TeacherApi
from service.experiments.report import figures as fig
from service.experiments.report import html, table
from service.experiments.report.data import ExperimentData, load_experiment
from service.experiments.report.describe import describe_figure
from service.experiments.report.interactive import write_interactive
from service.experiments.spec import ExperimentSpec


@dataclass(frozen=True)
class ReportResult:
    directory: Path
    files: list[Path]
    markdown_table: str
    data: ExperimentData


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text)


def figure_set(data: ExperimentData) -> list[tuple[str, str, object]]:
    """(file name, caption, builder) for every figure the data supports, in page order."""
    planned: list[tuple[str, str, object]] = []
    names = {"-": "solid", ":": "dotted", "-.": "dash-dotted"}
    styles = ", ".join(
        f"{names[fig.CHANGE_STYLES[i % 3]]} {v}" for i, v in enumerate(data.curricula)
    )
    changes = f" (grey verticals: task changes, {styles})" if styles else ""
    for algo in data.algorithms:
        slug = _slug(algo)
        planned += [
            (
                f"training-{slug}.png",
                f"Training curves, {algo}{changes}",
                lambda a=algo: fig.training_curves(data, a),
            ),
            (
                f"evaluation-{slug}.png",
                f"Evaluation curves on the target task, {algo}{changes}",
                lambda a=algo: fig.evaluation_curves(data, a),
            ),
            (
                f"progression-{slug}.png",
                f"Task progression per seed, {algo}",
                lambda a=algo: fig.task_progression(data, a),
            ),
        ]
    planned += [
        (
            "scatter.png",
            "Baseline vs curriculum (as Figure 6.5)",
            lambda: fig.baseline_scatter(data),
        ),
        (
            "radar.png",
            "Radar charts per target task (as Figure 6.6)",
            lambda: fig.radar_charts(data),
        ),
    ]
    return planned


def build_report(
    api: TeacherApi, name: str, directory: Path, spec: ExperimentSpec | None = None
) -> ReportResult:
    """Fetch the experiment from the teacher and write the whole report to `directory`."""
    import matplotlib.pyplot as plt

    data = load_experiment(api, name, spec)
    directory.mkdir(parents=True, exist_ok=True)
    rows = table.rows(data)
    markdown = table.to_markdown(rows)
    files = []
    for file_name, text in {
        "results.csv": table.to_csv(rows),
        "results.md": markdown,
        "runs.csv": table.runs_csv(data),
    }.items():
        (directory / file_name).write_text(text)
        files.append(directory / file_name)
    drawn, series = [], {}
    for file_name, caption, build in figure_set(data):
        figure = build()  # type: ignore[operator]
        if figure is None:
            continue
        series[file_name] = describe_figure(figure)
        figure.savefig(directory / file_name, dpi=110)
        plt.close(figure)
        drawn.append((file_name, caption))
        files.append(directory / file_name)
    (directory / "figures.json").write_text(json.dumps(series, indent=1) + "\n")
    files.append(write_interactive(data, directory / "interactive.html"))
    (directory / "index.html").write_text(html.page(data, rows, drawn))
    files += [directory / "figures.json", directory / "index.html"]
    return ReportResult(directory, files, markdown, data)
