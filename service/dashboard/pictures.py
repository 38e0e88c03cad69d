"""Task pictures drawn from the layout spec, in the colours of the thesis' Figure 5.1.

Green is the goal, blue are the hazards (their cost radius; overlaps darken), yellow are
the start regions with an opacity that grows with the chance of starting at a point
there (region probability / area), so the hard side's extra weight is visible. A layout
that mirrors goal and hazards shows the mirrored copy dashed. The SVG is built from the
same `TaskLayout` the trainer builds its environment from, so the picture cannot drift
from the task. The view is cropped to what the task uses (the arena's edge shows when
it is in view), with a 1 m grid for scale.
"""

import math
from html import escape

from schemas import TaskLayout, TaskSpec

GOAL = "#2f9e44"
HAZARD = "#1c5fbf"
START = "#f2b700"


def task_svg(task: TaskSpec, size: int = 260, is_target: bool = False) -> str:
    """One task as a standalone SVG document."""
    title = f"Task {task.id}: {task.name}" + (" (target)" if is_target else "")
    if task.layout is None:
        body = _text(size / 2, size / 2, "no layout", 13, "middle", "#777")
        return _document(size, size, title, body, 0)
    return _document(size, size, title, _layout(task.layout, size), len(task.layout.hazards))


def _layout(layout: TaskLayout, size: int) -> str:
    left, bottom, side = _view(layout)
    scale = size / side

    def px(x: float) -> float:
        return round((x - left) * scale, 2)

    def py(y: float) -> float:
        return round((bottom + side - y) * scale, 2)

    half = layout.arena_half_size
    arena = round(2 * half * scale, 2)
    parts = [
        f'<rect x="0" y="0" width="{size}" height="{size}" fill="#e9ecef"/>',
        f'<rect class="arena" x="{px(-half)}" y="{py(half)}" width="{arena}" height="{arena}" '
        'fill="#fafaf7" stroke="#868e96" stroke-width="1.5"/>',
        _grid(size, left, bottom, side, scale),
    ]
    total = sum(region.weight for region in layout.starts)
    densities = [
        region.weight / total / ((region.xmax - region.xmin) * (region.ymax - region.ymin))
        for region in layout.starts
    ]
    top = max(densities)
    for region, density in zip(layout.starts, densities, strict=True):
        share = region.weight / total
        opacity = round(0.15 + 0.7 * density / top, 3)
        x, y = px(region.xmin), py(region.ymax)
        width = round((region.xmax - region.xmin) * scale, 2)
        height = round((region.ymax - region.ymin) * scale, 2)
        tag = f", {escape(region.side)}" if region.side else ""
        parts.append(
            f'<rect class="start" x="{x}" y="{y}" width="{width}" height="{height}" '
            f'fill="{START}" fill-opacity="{opacity}" stroke="{START}" stroke-width="0.8">'
            f"<title>start region: {share:.0%} of starts{tag}</title></rect>"
        )
        if width > 30 and height > 14:
            parts.append(_text(x + width / 2, y + height / 2 + 4, f"{share:.0%}", 10, "middle"))
    if layout.mirror_probability > 0:
        for hazard in layout.hazards:
            parts.append(_circle("mirror", px(hazard.x), py(-hazard.y), hazard.radius * scale))
        goal = layout.goal
        parts.append(_circle("mirror", px(goal.x), py(-goal.y), goal.radius * scale))
        parts.append(
            _text(size - 4, size - 5, f"mirrored {layout.mirror_probability:.0%}", 10, "end")
        )
    for hazard in layout.hazards:
        parts.append(_circle("hazard", px(hazard.x), py(hazard.y), hazard.radius * scale))
    goal = layout.goal
    parts.append(_circle("goal", px(goal.x), py(goal.y), goal.radius * scale))
    parts.append(_text(4, 12, f"grid 1 m, view {side:.1f} m", 9, "start", "#868e96"))
    return "".join(parts)


def _view(layout: TaskLayout, margin: float = 0.6) -> tuple[float, float, float]:
    """The square (left, bottom, side) around everything drawn, within the arena.

    Tasks often use a small part of a large arena; cropping keeps hazards legible.
    """
    circles = [layout.goal, *layout.hazards]
    xs = [c.x - c.radius for c in circles] + [c.x + c.radius for c in circles]
    ys = [c.y - c.radius for c in circles] + [c.y + c.radius for c in circles]
    if layout.mirror_probability > 0:
        ys += [-y for y in ys]
    xs += [r.xmin for r in layout.starts] + [r.xmax for r in layout.starts]
    ys += [r.ymin for r in layout.starts] + [r.ymax for r in layout.starts]
    half = layout.arena_half_size
    side = min(2 * half, max(max(xs) - min(xs), max(ys) - min(ys)) + 2 * margin)
    cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
    left = min(max(cx - side / 2, -half), half - side)
    bottom = min(max(cy - side / 2, -half), half - side)
    return left, bottom, side


def _grid(size: int, left: float, bottom: float, side: float, scale: float) -> str:
    """Faint lines every metre, so distances can be read off the picture."""
    lines = []
    for metre in range(math.ceil(left), math.floor(left + side) + 1):
        at = round((metre - left) * scale, 2)
        lines.append(f'<line x1="{at}" y1="0" x2="{at}" y2="{size}"/>')
    for metre in range(math.ceil(bottom), math.floor(bottom + side) + 1):
        at = round((bottom + side - metre) * scale, 2)
        lines.append(f'<line x1="0" y1="{at}" x2="{size}" y2="{at}"/>')
    return f'<g stroke="#dee2e6" stroke-width="0.6">{"".join(lines)}</g>'


def _circle(kind: str, cx: float, cy: float, r: float) -> str:
    r = round(max(r, 1.5), 2)
    if kind == "goal":
        style = f'fill="{GOAL}" fill-opacity="0.85" stroke="#1b6b2b" stroke-width="1"'
    elif kind == "hazard":
        style = f'fill="{HAZARD}" fill-opacity="0.45" stroke="{HAZARD}" stroke-width="0.8"'
    else:
        style = 'fill="none" stroke="#666" stroke-width="0.8" stroke-dasharray="3 2"'
    return f'<circle class="{kind}" cx="{cx}" cy="{cy}" r="{r}" {style}/>'


def _text(x: float, y: float, text: str, size: int, anchor: str, fill: str = "#333") -> str:
    return (
        f'<text x="{round(x, 2)}" y="{round(y, 2)}" font-size="{size}" text-anchor="{anchor}" '
        f'font-family="sans-serif" fill="{fill}">{escape(text)}</text>'
    )


def _document(width: int, height: int, title: str, body: str, hazards: int) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img" data-hazards="{hazards}">'
        f"<title>{escape(title)}</title>{body}</svg>"
    )
