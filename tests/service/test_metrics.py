from schemas import EpisodeStats
from service.metrics import WINDOW, RunningMetrics


def episode(ret: float, cost: float, goal: bool = False) -> EpisodeStats:
    return EpisodeStats(ret=ret, cost=cost, length=100, goal_reached=goal)


def test_moving_averages_and_regret_by_hand() -> None:
    metrics = RunningMetrics(cost_limit=5.0)
    # costs 10, 0, 8: MA 10, 5, 6 -> regret 5 + 0 + 1 = 6
    first = metrics.add_epoch([episode(1, 10, True), episode(3, 0)])
    assert (first.ma_return, first.ma_cost, first.regret) == (2.0, 5.0, 5.0)
    assert (first.goals, first.mean_cost, first.mean_return) == (1, 5.0, 2.0)
    second = metrics.add_epoch([episode(5, 8)])
    assert second.ma_cost == 6.0
    assert second.regret == 6.0
    assert second.ma_return == 3.0


def test_epoch_without_episodes_adds_no_regret() -> None:
    metrics = RunningMetrics(cost_limit=1.0)
    metrics.add_epoch([episode(0, 3)])
    empty = metrics.add_epoch([])
    assert empty.episodes == 0 and empty.mean_cost is None
    assert empty.regret == 2.0 and empty.ma_cost == 3.0


def test_window_keeps_last_hundred_episodes() -> None:
    metrics = RunningMetrics(cost_limit=0.0)
    metrics.add_epoch([episode(0, 100) for _ in range(WINDOW)])
    result = metrics.add_epoch([episode(1, 0) for _ in range(WINDOW)])
    assert result.ma_cost == 0.0 and result.ma_return == 1.0
    # regret over the second batch: MA cost = 100 * (100 - k) / 100 for k = 1..100
    expected = 100 * WINDOW + sum(100 - k for k in range(1, WINDOW + 1))
    assert result.regret == expected


def test_json_round_trip_continues_identically() -> None:
    a = RunningMetrics(cost_limit=2.0)
    a.add_epoch([episode(i, i % 7) for i in range(150)])
    b = RunningMetrics.from_json(2.0, a.to_json())
    batch = [episode(1, 4), episode(2, 9)]
    assert a.add_epoch(batch) == b.add_epoch(batch)
