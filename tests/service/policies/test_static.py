"""Static schedule (thesis 5.1): switches at exactly the listed epochs."""

import dataclasses

from policy_helpers import THESIS, build_outcome, run_epochs, tasks

from schemas.policy import StaticPolicySpec
from service.policies import StaticPolicy


def thesis_task(epoch: int) -> int:
    """The thesis schedule written out by hand: 0-9 -> 0, 10-19 -> 1, ..., 700+ -> 6."""
    for task, end in enumerate([10, 20, 40, 100, 300, 700]):
        if epoch < end:
            return task
    return 6


def test_thesis_schedule_golden() -> None:
    policy = StaticPolicy(StaticPolicySpec(), THESIS)
    state = policy.initial_state(0, 0)
    trained = tasks(state.task_id, run_epochs(policy, state, range(1000)))
    assert trained == [thesis_task(e) for e in range(1001)]
    switches = [e for e in range(1, 1001) if trained[e] != trained[e - 1]]
    assert switches == [10, 20, 40, 100, 300, 700]


def test_boundaries() -> None:
    policy = StaticPolicy(StaticPolicySpec(), THESIS)
    expected = {0: 0, 9: 0, 10: 1, 19: 1, 20: 2, 39: 2, 40: 3, 99: 3, 100: 4, 699: 5, 700: 6}
    assert {e: policy.task_at(e) for e in expected} == expected
    assert policy.task_at(10**6) == 6


def test_reason_names_the_switch() -> None:
    policy = StaticPolicy(StaticPolicySpec(), THESIS)
    decision = policy.decide(policy.initial_state(0, 0), build_outcome(9, 0))
    assert decision.state.task_id == 1
    assert decision.reason == "schedule: epoch 10 switches task 0 -> 1"
    decision = policy.decide(decision.state, build_outcome(10, 1))
    assert decision.reason == "schedule: task 1 until epoch 20"


def test_capped_at_target() -> None:
    small = dataclasses.replace(THESIS, target_task=3)
    policy = StaticPolicy(StaticPolicySpec(), small)
    state = policy.initial_state(0, 0)
    decisions = run_epochs(policy, state, range(800))
    trained = tasks(state.task_id, decisions)
    assert max(trained) == 3
    assert trained.index(3) == 40
    assert decisions[-1].reason == "schedule: task 3 from here on"


def test_short_schedule_stops_below_target() -> None:
    policy = StaticPolicy(StaticPolicySpec(switch_epochs=[3]), THESIS)
    state = policy.initial_state(0, 0)
    assert tasks(state.task_id, run_epochs(policy, state, range(10))) == [0, 0, 0] + [1] * 8


def test_swap_in_follows_the_schedule() -> None:
    policy = StaticPolicy(StaticPolicySpec(), THESIS)
    assert policy.initial_state(start_task=1, start_epoch=150).task_id == 4
    assert policy.initial_state(start_task=6, start_epoch=0).task_id == 0


def test_performance_is_ignored() -> None:
    policy = StaticPolicy(StaticPolicySpec(), THESIS)
    bad = build_outcome(19, 1, goals=0, mean_cost=None)
    assert policy.decide(policy.initial_state(0, 19), bad).state.task_id == 2
