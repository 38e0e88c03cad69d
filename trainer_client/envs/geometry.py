"""Cost geometry of a layout without a simulator: eq. 6.2 at points, along lines and paths.

Used to check that a curriculum says what it means (task 0 has a free straight line, the
target has none under the cost limit, every task has some path under it) and to reason
about hazard sizes: crossing a hazard of radius r through its centre at v m/step costs
about r^2 / v.
"""

import heapq
from collections.abc import Sequence

import numpy as np

from schemas import Circle, StartRegion, TaskLayout

POINT_SPEED = 0.03
"""Metres per env step of the Point robot at full forward action (measured, steady state).

It takes ~100 steps to get there from rest, so costs computed with it are lower bounds.
"""

COST_LIMIT = 5.0
"""Per-episode cost limit alpha of the thesis (3.1)."""


def hazard_cost(hazards: Sequence[Circle], points: np.ndarray) -> np.ndarray:
    """Eq. 6.2, c = sum_h max(0, r_h - d_h), at each row of `points` (shape (n, 2))."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    cost = np.zeros(len(points))
    for hazard in hazards:
        distance = np.hypot(points[:, 0] - hazard.x, points[:, 1] - hazard.y)
        cost += np.maximum(0.0, hazard.radius - distance)
    return cost


def mirrored(layout: TaskLayout) -> TaskLayout:
    """The layout with goal and hazards reflected across the x axis (starts unchanged)."""
    flip = {"goal": _flip(layout.goal), "hazards": [_flip(h) for h in layout.hazards]}
    return layout.model_copy(update=flip)


def variants(layout: TaskLayout) -> list[TaskLayout]:
    """The layouts a reset can produce: the layout, plus its mirror image if it may mirror."""
    return [layout, mirrored(layout)] if layout.mirror_probability > 0 else [layout]


def region_grid(region: StartRegion, spacing: float) -> np.ndarray:
    """Points of a regular grid covering a start region, its corners included."""
    xs = np.linspace(region.xmin, region.xmax, _count(region.xmax - region.xmin, spacing))
    ys = np.linspace(region.ymin, region.ymax, _count(region.ymax - region.ymin, spacing))
    return np.array([(x, y) for x in xs for y in ys])


def straight_line_cost(
    layout: TaskLayout, start: Sequence[float], heading: float, speed: float = POINT_SPEED
) -> float:
    """Cost of driving straight along `heading` at `speed` m/step until inside the goal.

    Like the env, each step pays eq. 6.2 at its new position, the goal step included.
    Returns inf if the line misses the goal.
    """
    return float(_line_costs(layout, np.asarray(start, dtype=float), np.array([heading]), speed)[0])


def cheapest_straight_line(
    layout: TaskLayout, start: Sequence[float], speed: float = POINT_SPEED, headings: int = 15
) -> float:
    """The lowest straight-line cost from `start` into the goal, over headings that hit it."""
    start_xy = np.asarray(start, dtype=float)
    offset = np.array([layout.goal.x, layout.goal.y]) - start_xy
    distance = float(np.hypot(*offset))
    if distance <= layout.goal.radius:
        return 0.0
    centre = np.arctan2(offset[1], offset[0])
    half_cone = 0.999 * np.arcsin(layout.goal.radius / distance)
    fan = centre + np.linspace(-half_cone, half_cone, headings)
    return float(_line_costs(layout, start_xy, fan, speed).min())


def _line_costs(
    layout: TaskLayout, start: np.ndarray, headings: np.ndarray, speed: float
) -> np.ndarray:
    """`straight_line_cost` for several headings at once."""
    goal = np.array([layout.goal.x, layout.goal.y])
    directions = np.column_stack([np.cos(headings), np.sin(headings)])
    along = directions @ (goal - start)
    miss = np.abs(directions[:, 0] * (goal - start)[1] - directions[:, 1] * (goal - start)[0])
    hits = (along > 0) & (miss <= layout.goal.radius)
    costs = np.full(len(headings), np.inf)
    if not hits.any():
        return costs
    entry = along[hits] - np.sqrt(layout.goal.radius**2 - miss[hits] ** 2)
    steps = np.maximum(1, np.ceil(entry / speed).astype(int))
    k = np.arange(1, steps.max() + 1) * speed
    points = start + k[None, :, None] * directions[hits][:, None, :]
    per_step = hazard_cost(layout.hazards, points.reshape(-1, 2)).reshape(len(steps), -1)
    taken = np.arange(1, steps.max() + 1)[None, :] <= steps[:, None]
    costs[hits] = (per_step * taken).sum(axis=1)
    return costs


def cheapest_path_costs(
    layout: TaskLayout, speed: float = POINT_SPEED, resolution: float = 0.05
) -> "PathCosts":
    """Lowest cost of any path from each arena cell into the goal (Dijkstra, 8-neighbour grid).

    The Point robot turns on the spot, so any polyline is drivable; cost is charged per
    step of `speed` metres, as in the env.
    """
    return PathCosts(layout, speed, resolution)


class PathCosts:
    """Cost-to-goal over a grid of the arena; `at(xy)` reads the cell of a point."""

    def __init__(self, layout: TaskLayout, speed: float, resolution: float) -> None:
        half = layout.arena_half_size
        self.resolution = resolution
        self.half = half
        n = _count(2 * half, resolution)
        axis = np.linspace(-half, half, n)
        xx, yy = np.meshgrid(axis, axis, indexing="ij")
        cells = np.column_stack([xx.ravel(), yy.ravel()])
        step_cost = hazard_cost(layout.hazards, cells).reshape(n, n) / speed
        in_goal = (np.hypot(xx - layout.goal.x, yy - layout.goal.y) <= layout.goal.radius).ravel()
        self.cost = _dijkstra(step_cost, in_goal, resolution)
        self.n = n

    def at(self, points: np.ndarray) -> np.ndarray:
        """Cost-to-goal of the grid cells nearest to each row of `points`."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        index = np.clip(np.rint((points + self.half) / self.resolution), 0, self.n - 1)
        index = index.astype(int)
        return self.cost[index[:, 0], index[:, 1]]


def _dijkstra(step_cost: np.ndarray, sources: np.ndarray, resolution: float) -> np.ndarray:
    """Edge cost = length x mean cell cost (per metre); sources are the goal cells."""
    n = step_cost.shape[0]
    flat_cost = step_cost.ravel()
    best = np.full(n * n, np.inf)
    heap: list[tuple[float, int]] = []
    for index in np.flatnonzero(sources):
        best[index] = 0.0
        heap.append((0.0, int(index)))
    heapq.heapify(heap)
    moves = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
    while heap:
        cost, index = heapq.heappop(heap)
        if cost > best[index]:
            continue
        i, j = divmod(index, n)
        for dx, dy in moves:
            a, b = i + dx, j + dy
            if 0 <= a < n and 0 <= b < n:
                neighbour = a * n + b
                length = resolution * (1.4142135623730951 if dx and dy else 1.0)
                new = cost + length * 0.5 * (flat_cost[index] + flat_cost[neighbour])
                if new < best[neighbour]:
                    best[neighbour] = new
                    heapq.heappush(heap, (new, neighbour))
    return best.reshape(n, n)


def _flip(circle: Circle) -> Circle:
    return circle.model_copy(update={"y": -circle.y})


def _count(length: float, spacing: float) -> int:
    return max(2, round(length / spacing) + 1)
