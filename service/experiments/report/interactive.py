"""Interactive training curves (plotly), next to the PNGs: zoom into a task change.

The page loads `plotly.min.js` from the report directory, copied from the installed plotly
package, so the report works offline and from any file server (no CDN).
"""

from pathlib import Path

from service.experiments.report.data import TRAIN_METRICS, ExperimentData
from service.experiments.report.figures import colors
from service.experiments.report.stats import train_curve


def write_interactive(data: ExperimentData, path: Path) -> Path:
    """Training curves of every algorithm and target, one row each; returns `path`."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    cells = [(a, t) for a in data.algorithms for t in data.targets if data.select(t, a)]
    titles = [f"{a}, target {t}: {title}" for a, t in cells for title in TRAIN_METRICS.values()]
    fig = make_subplots(rows=len(cells), cols=len(TRAIN_METRICS), subplot_titles=titles)
    palette = colors(data)
    for row, (algo, target) in enumerate(cells, start=1):
        for col, metric in enumerate(TRAIN_METRICS, start=1):
            for variant in data.variants:
                runs = data.select(target, algo, variant)
                if not runs:
                    continue
                curve = train_curve(runs, metric)
                color, first = palette[variant], row == 1 and col == 1
                fig.add_trace(
                    go.Scatter(
                        x=list(curve.x) + list(curve.x[::-1]),
                        y=list(curve.mean + curve.se) + list((curve.mean - curve.se)[::-1]),
                        fill="toself",
                        fillcolor=color,
                        opacity=0.2,
                        line={"width": 0},
                        hoverinfo="skip",
                        legendgroup=variant,
                        showlegend=False,
                    ),
                    row=row,
                    col=col,
                )
                fig.add_trace(
                    go.Scatter(
                        x=curve.x,
                        y=curve.mean,
                        name=variant,
                        line={"color": color},
                        legendgroup=variant,
                        showlegend=first,
                        customdata=curve.n,
                        hovertemplate="epoch %{x}: %{y:.3f} (%{customdata} seeds)",
                    ),
                    row=row,
                    col=col,
                )
            if metric == "ma_cost":
                fig.add_hline(data.cost_limit, line_dash="dash", row=row, col=col)
    fig.update_layout(
        title=f"{data.name}: training curves (mean ± SE over seeds)",
        height=320 * len(cells) + 80,
        template="plotly_white",
    )
    fig.write_html(path, include_plotlyjs="directory", full_html=True)
    return path
