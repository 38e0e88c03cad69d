"""Pick which points of a long series to draw, so 3,000-epoch runs stay light in the browser.

Min-max bucketing on one guide series (the MA cost by default): each bucket keeps the
indices of its lowest and highest value, so cost spikes, the thing a safe-RL reader looks
for, survive the thinning. Indices a caller must keep (both sides of a task change, so a
step line stays exact) are always kept, as are the first and the last point.
"""

from collections.abc import Iterable, Sequence

DEFAULT_MAX_POINTS = 800
"""Points per series a page gets by default; a 3,000-epoch run is thinned to about this."""


def pick_indices(
    n: int,
    max_points: int,
    keep: Iterable[int] = (),
    guide: Sequence[float | None] | None = None,
) -> list[int]:
    """Sorted indices into a series of length `n`: all of them when `n <= max_points`.

    `keep` is dropped when it alone would take over a quarter of the budget (a policy that
    changes the task every epoch has nothing a few exact steps could show).
    """
    if n <= max_points:
        return list(range(n))
    chosen = {0, n - 1}
    kept = {index for index in keep if 0 <= index < n}
    if len(kept) <= max_points // 4:
        chosen |= kept
    per_bucket = 1 if guide is None else 2
    buckets = max(1, (max_points - len(chosen)) // per_bucket)
    for bucket in range(buckets):
        lo, hi = bucket * n // buckets, (bucket + 1) * n // buckets
        if hi <= lo:
            continue
        values = [] if guide is None else [(guide[i], i) for i in range(lo, hi)]
        values = [(value, i) for value, i in values if value is not None]
        if not values:
            chosen.add(lo)
            continue
        chosen.add(min(values)[1])
        chosen.add(max(values)[1])
    return sorted(chosen)


def change_indices(values: Sequence[int]) -> list[int]:
    """Both sides of every change, so a step line drawn from the picked points is exact."""
    indices = []
    for index in range(1, len(values)):
        if values[index] != values[index - 1]:
            indices += [index - 1, index]
    return indices


def step_points(values: Sequence[int], max_points: int) -> list[int]:
    """The few indices that draw a step line exactly: the start, each change, the end."""
    indices = [0] if values else []
    indices += [i for i in range(1, len(values)) if values[i] != values[i - 1]]
    if len(values) > 1:
        indices.append(len(values) - 1)
    if len(indices) > max_points:
        return pick_indices(len(values), max_points)
    return indices
