"""Read back what a matplotlib figure actually draws: the JSON sidecar of every PNG.

The series are taken from the artists on the axes, not from the data that went in, so a
test (or a reader) checking `figures.json` checks the picture itself: which lines exist,
their labels, their points, dashed or not, and the shaded bands.
"""

from typing import Any

import numpy as np
from matplotlib.collections import PathCollection, PolyCollection
from matplotlib.figure import Figure


def _floats(values: Any) -> list[float | None]:
    array = np.asarray(values, dtype=float).ravel()
    return [None if not np.isfinite(v) else round(float(v), 6) for v in array]


def describe_figure(fig: Figure) -> dict[str, Any]:
    """Title, and per axes: labels, lines (x, y, style), bands and scatter points."""
    suptitle = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return {"title": suptitle, "axes": [_axes(ax) for ax in fig.axes]}


def _axes(ax: Any) -> dict[str, Any]:
    lines = []
    for line in ax.get_lines():
        lines.append(
            {
                "label": line.get_label(),
                "gid": line.get_gid(),
                "x": _floats(line.get_xdata()),
                "y": _floats(line.get_ydata()),
                "linestyle": line.get_linestyle(),
                "color": _hex(line.get_color()),
            }
        )
    bands, points = [], []
    for collection in ax.collections:
        if isinstance(collection, PathCollection):
            offsets = np.asarray(collection.get_offsets(), dtype=float)
            points.append(
                {
                    "label": collection.get_label(),
                    "x": _floats(offsets[:, 0]),
                    "y": _floats(offsets[:, 1]),
                }
            )
        elif isinstance(collection, PolyCollection):
            vertices = np.concatenate([p.vertices for p in collection.get_paths()] or [[]])
            bands.append(
                {
                    "color": _hex(collection.get_facecolor()[0]),
                    "vertices": len(vertices),
                    "ymin": _floats([vertices[:, 1].min()])[0] if len(vertices) else None,
                    "ymax": _floats([vertices[:, 1].max()])[0] if len(vertices) else None,
                }
            )
    legend = ax.get_legend()
    return {
        "title": ax.get_title(),
        "xlabel": ax.get_xlabel(),
        "ylabel": ax.get_ylabel(),
        "lines": lines,
        "bands": bands,
        "points": points,
        "legend": [t.get_text() for t in legend.get_texts()] if legend else [],
    }


def _hex(color: Any) -> str:
    from matplotlib.colors import to_hex

    return to_hex(color, keep_alpha=False)
