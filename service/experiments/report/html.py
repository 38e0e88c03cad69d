"""The report page: one self-contained HTML file next to its PNG figures."""

import html
from datetime import UTC, datetime

from service.experiments.report.data import ExperimentData
from service.experiments.report.table import DISPLAY_COLUMNS, Row, display_cells

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1300px; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
img { max-width: 100%; border: 1px solid #eee; margin: 0.5em 0; }
.note { color: #666; } .warn { color: #a60; font-weight: bold; }
"""


def _e(text: object) -> str:
    return html.escape(str(text))


def page(data: ExperimentData, table: list[Row], figures: list[tuple[str, str]]) -> str:
    """`figures`: (file name, caption) pairs, in display order."""
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>safestep experiment {_e(data.name)}</title><style>{STYLE}</style></head><body>",
        f"<h1>Experiment {_e(data.name)}</h1>",
        f"<p class='note'>Built {datetime.now(UTC):%Y-%m-%d %H:%M UTC} from the teacher's "
        "stored progressions. Training metrics are MA-100 over episodes; regret is the "
        "cumulative constraint-violation regret (thesis eq. 3.5); mean ± standard error "
        "over seeds.</p>",
    ]
    if data.in_progress:
        done = sum(min(r.epochs_done, r.budget) for r in data.runs)
        total = sum(r.budget for r in data.runs)
        parts.append(
            f"<p class='warn'>In progress: {done} of {total} epochs recorded. Final values "
            "are those of the last epoch recorded so far.</p>"
        )
    parts += [_variants(data), "<h2>Results</h2>", _results(table)]
    parts.append(
        "<h2>Figures</h2><p><a href='interactive.html'>Interactive training curves</a> "
        "(plotly, works offline). The series of every figure are in "
        "<a href='figures.json'>figures.json</a>; per-run numbers in "
        "<a href='runs.csv'>runs.csv</a>, the table in <a href='results.csv'>results.csv</a>."
        "</p>"
    )
    for name, caption in figures:
        parts.append(f"<h3>{_e(caption)}</h3><img src='{_e(name)}' alt='{_e(caption)}'>")
    parts += ["<h2>Runs</h2>", _runs(data), "</body></html>"]
    return "\n".join(parts) + "\n"


def _variants(data: ExperimentData) -> str:
    rows = [
        "<table><tr><th class='l'>variant</th><th>target</th><th class='l'>policy</th>"
        "<th class='l'>on a task change</th></tr>"
    ]
    for (variant, target), policy in data.policies.items():
        rows.append(
            f"<tr><td class='l'>{_e(variant)}</td><td>{target}</td><td class='l'>{_e(policy)}"
            f"</td><td class='l'>{_e(data.task_change[variant])}</td></tr>"
        )
    rows.append("</table>")
    return "<h2>Variants</h2>" + "".join(rows)


def _results(table: list[Row]) -> str:
    out = ["<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in DISPLAY_COLUMNS) + "</tr>"]
    for row in table:
        out.append("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in display_cells(row)) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _runs(data: ExperimentData) -> str:
    out = [
        "<table><tr><th class='l'>run</th><th class='l'>name</th><th>status</th>"
        "<th>epochs</th><th>task</th><th>target reached at</th><th>regret</th></tr>"
    ]
    for r in data.runs:
        reached = "-" if r.target_reached_at is None else r.target_reached_at
        out.append(
            f"<tr><td class='l'>{_e(r.run.id)}</td><td class='l'>{_e(r.run.name or '')}</td>"
            f"<td>{_e(r.run.status)}</td><td>{r.epochs_done}/{r.budget}</td>"
            f"<td>{r.run.current_task}/{r.target}</td><td>{reached}</td>"
            f"<td>{r.run.regret:.0f}</td></tr>"
        )
    out.append("</table>")
    return "".join(out)
