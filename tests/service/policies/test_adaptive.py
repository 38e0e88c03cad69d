"""Adaptive curriculum (thesis 5.2.1, Algorithm 1): kappa safe successes advance a task."""

import pytest
from policy_helpers import THESIS, build_outcome, run_epochs, tasks

from schemas.policy import AdaptivePolicySpec
from service.policies import AdaptivePolicy
from service.policies.adaptive import AdaptiveState, judge_epoch


@pytest.mark.parametrize(
    ("goals", "mean_cost", "successful"),
    [
        (1, 0.0, True),
        (3, 5.0, True),  # cost equal to beta * alpha is allowed (Algorithm 1, line 10)
        (1, 5.01, False),
        (0, 0.0, False),  # safe but no goal reached
        (1, None, False),  # no finished episode, no expected cost
        (0, None, False),
    ],
)
def test_success_needs_a_goal_and_low_cost(
    goals: int, mean_cost: float | None, successful: bool
) -> None:
    ok, _ = judge_epoch(build_outcome(0, 0, goals=goals, mean_cost=mean_cost), 1.0, 5.0)
    assert ok is successful


def test_beta_scales_the_cost_bound() -> None:
    outcome = build_outcome(0, 0, mean_cost=3.0)
    assert judge_epoch(outcome, 1.0, 5.0)[0]
    assert not judge_epoch(outcome, 0.5, 5.0)[0]
    assert judge_epoch(outcome, 1.5, 2.0)[0]


def test_golden_sequence_counts_successes_not_streaks() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(beta=1.0, kappa=3), THESIS)
    pattern = "SFSFFS" + "SSS" + "FFSSFS"  # S = successful epoch, F = cost over the limit

    def outcome(epoch: int, task: int):
        return build_outcome(epoch, task, mean_cost=1.0 if pattern[epoch] == "S" else 9.0)

    state = policy.initial_state(0, 0)
    decisions = run_epochs(policy, state, range(len(pattern)), outcome)
    assert tasks(0, decisions) == [0] * 6 + [1] * 3 + [2] * 6 + [3]
    assert [d.state.successes for d in decisions] == [1, 1, 2, 2, 2, 0, 1, 2, 0, 0, 0, 1, 2, 2, 0]
    assert decisions[5].reason == "advanced to task 1 after 3 successful epochs"
    assert decisions[3].reason == "2/3 successful epochs on task 0 (mean cost 9 > 5)"


def test_reset_after_advancing() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(kappa=20), THESIS)
    state = AdaptiveState(task_id=2, successes=19, epochs_on_task=40)
    new = policy.decide(state, build_outcome(100, 2)).state
    assert new == AdaptiveState(task_id=3, successes=0, epochs_on_task=0)


def test_thesis_setting_reaches_the_target_and_stays() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(beta=1.0, kappa=20), THESIS)
    state = policy.initial_state(0, 0)
    decisions = run_epochs(policy, state, range(200))
    trained = tasks(0, decisions)
    assert [trained.index(t) for t in range(7)] == [0, 20, 40, 60, 80, 100, 120]
    assert max(trained) == 6
    assert decisions[-1].state.successes == 80
    assert decisions[-1].reason == "80/20 successful epochs on target task 6 (goal reached " + (
        "with mean cost 0 <= 5)"
    )


def test_strict_beta_never_advances_when_costs_exceed_it() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(beta=0.5, kappa=5), THESIS)

    def outcome(epoch: int, task: int):
        return build_outcome(epoch, task, goals=4, mean_cost=2.6)  # under alpha, over 0.5*alpha

    decisions = run_epochs(policy, policy.initial_state(0, 0), range(1000), outcome)
    assert {d.state.task_id for d in decisions} == {0}
    assert decisions[-1].state.successes == 0
    assert decisions[-1].state.epochs_on_task == 1000


def test_epoch_on_another_task_is_not_counted() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(kappa=2), THESIS)
    state = AdaptiveState(task_id=2, successes=1, epochs_on_task=5)
    decision = policy.decide(state, build_outcome(30, 1))
    assert decision.state == state
    assert decision.reason == "epoch 30 ran task 1, not 2: not counted"


def test_swap_in_starts_at_the_start_task() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(), THESIS)
    assert policy.initial_state(start_task=3, start_epoch=77) == AdaptiveState(task_id=3)
    assert policy.initial_state(start_task=9, start_epoch=0).task_id == 6


def test_describe_shows_successes_against_kappa() -> None:
    policy = AdaptivePolicy(AdaptivePolicySpec(kappa=10), THESIS)
    info = policy.describe(AdaptiveState(task_id=1, successes=4, epochs_on_task=9))
    assert info["successes"] == 4
    assert info["kappa"] == 10
    assert info["at_target"] is False
