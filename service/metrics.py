"""Training metrics of SPEC section 2, kept incrementally so a report costs O(1).

MA-100 return and cost are moving averages over the last 100 finished episodes of the run
(across tasks). Regret (thesis eq. 3.5) accumulates max(0, MA100_cost - alpha) once per
finished episode, over the whole curriculum.
"""

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from schemas.epoch import EpisodeStats

WINDOW = 100


@dataclass(frozen=True)
class EpochMetrics:
    """Metrics right after one epoch."""

    episodes: int
    goals: int
    mean_return: float | None
    mean_cost: float | None
    ma_return: float | None
    ma_cost: float | None
    regret: float


@dataclass(frozen=True)
class StoredEpochMetrics:
    """What the teacher stored for one epoch, without the summary: cheap to read in bulk."""

    epoch: int
    task_id: int
    episodes: int
    goals: int
    epoch_cost: float | None
    ma_return: float | None
    ma_cost: float | None
    regret: float

    @classmethod
    def from_stored(cls, epoch: int, task_id: int, metrics: dict[str, Any]) -> "StoredEpochMetrics":
        """From an epoch row's `metrics` column (written by the core's `record_epoch`)."""
        return cls(
            epoch=epoch,
            task_id=task_id,
            episodes=metrics["episodes"],
            goals=metrics["goals"],
            epoch_cost=metrics["epoch_cost"],
            ma_return=metrics["ma_return"],
            ma_cost=metrics["ma_cost"],
            regret=metrics["regret"],
        )


class RunningMetrics:
    """The episode window and the cumulative regret of one run."""

    def __init__(
        self,
        cost_limit: float,
        returns: Iterable[float] = (),
        costs: Iterable[float] = (),
        regret: float = 0.0,
        episodes: int = 0,
    ) -> None:
        self.cost_limit = cost_limit
        self.returns: deque[float] = deque(returns, maxlen=WINDOW)
        self.costs: deque[float] = deque(costs, maxlen=WINDOW)
        self.regret = regret
        self.episodes = episodes

    @property
    def ma_return(self) -> float | None:
        return sum(self.returns) / len(self.returns) if self.returns else None

    @property
    def ma_cost(self) -> float | None:
        return sum(self.costs) / len(self.costs) if self.costs else None

    def add_epoch(self, episodes: list[EpisodeStats]) -> EpochMetrics:
        """Fold one epoch's finished episodes in, in order, and return the epoch's metrics."""
        for episode in episodes:
            self.returns.append(episode.ret)
            self.costs.append(episode.cost)
            self.regret += max(0.0, sum(self.costs) / len(self.costs) - self.cost_limit)
        self.episodes += len(episodes)
        count = len(episodes)
        return EpochMetrics(
            episodes=count,
            goals=sum(episode.goal_reached for episode in episodes),
            mean_return=sum(e.ret for e in episodes) / count if count else None,
            mean_cost=sum(e.cost for e in episodes) / count if count else None,
            ma_return=self.ma_return,
            ma_cost=self.ma_cost,
            regret=self.regret,
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "returns": list(self.returns),
            "costs": list(self.costs),
            "regret": self.regret,
            "episodes": self.episodes,
        }

    @classmethod
    def from_json(cls, cost_limit: float, data: dict[str, Any]) -> "RunningMetrics":
        return cls(cost_limit, data["returns"], data["costs"], data["regret"], data["episodes"])
