"""Means over seeds with standard errors: the curves' bands and the table's numbers."""

import math
import warnings
from dataclasses import dataclass

import numpy as np

from service.experiments.report.data import RunData


@dataclass(frozen=True)
class Estimate:
    """A mean over seeds and its standard error (None with fewer than two seeds)."""

    mean: float | None
    se: float | None
    n: int

    def text(self, digits: int = 2) -> str:
        if self.mean is None:
            return "-"
        if self.se is None:
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}"


def estimate(values: list[float | None]) -> Estimate:
    """Mean and standard error (sample std / sqrt(n)) of the values that exist."""
    present = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(present)
    if n == 0:
        return Estimate(None, None, 0)
    mean = sum(present) / n
    if n < 2:
        return Estimate(mean, None, n)
    var = sum((v - mean) ** 2 for v in present) / (n - 1)
    return Estimate(mean, math.sqrt(var / n), n)


@dataclass(frozen=True)
class Curve:
    """A metric over epochs, mean over the seeds that reached each epoch, with its SE."""

    x: np.ndarray
    mean: np.ndarray
    se: np.ndarray
    n: np.ndarray


def mean_curve(series: list[tuple[np.ndarray, np.ndarray]]) -> Curve:
    """Align (epochs, values) series on their epochs; runs in progress simply end earlier."""
    xs = sorted({float(x) for epochs, _ in series for x in epochs})
    index = {x: i for i, x in enumerate(xs)}
    grid = np.full((len(series), len(xs)), np.nan)
    for row, (epochs, values) in enumerate(series):
        for x, v in zip(epochs, values, strict=True):
            grid[row, index[float(x)]] = v
    n = np.sum(np.isfinite(grid), axis=0)
    keep = n > 0
    grid, n = grid[:, keep], n[keep]
    mean = np.nanmean(grid, axis=0) if grid.size else np.array([])
    with warnings.catch_warnings():  # a single seed has no spread: SE 0 below
        warnings.simplefilter("ignore", RuntimeWarning)
        std = np.nanstd(grid, axis=0, ddof=1) if grid.size else np.array([])
    se = np.where(n > 1, std / np.sqrt(np.maximum(n, 1)), 0.0)
    return Curve(np.array(xs)[keep], mean, se, n)


def train_curve(runs: list[RunData], metric: str) -> Curve:
    return mean_curve([r.series(metric) for r in runs])


def eval_curve(runs: list[RunData], metric: str) -> Curve:
    return mean_curve([r.eval_series(metric) for r in runs])
