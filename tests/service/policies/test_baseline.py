"""Baseline: the target task from the first epoch to the last."""

from policy_helpers import THESIS, build_outcome, run_epochs, tasks

from schemas.policy import BaselinePolicySpec
from service.policies import BaselinePolicy


def test_always_the_target_task() -> None:
    policy = BaselinePolicy(BaselinePolicySpec(), THESIS)
    state = policy.initial_state(0, 0)
    decisions = run_epochs(policy, state, range(50))
    assert tasks(state.task_id, decisions) == [6] * 51
    assert decisions[0].reason == "baseline: always the target task 6"


def test_swap_in_jumps_to_the_target() -> None:
    policy = BaselinePolicy(BaselinePolicySpec(), THESIS)
    assert policy.initial_state(start_task=2, start_epoch=80).task_id == 6


def test_ignores_a_failing_epoch() -> None:
    policy = BaselinePolicy(BaselinePolicySpec(), THESIS)
    bad = build_outcome(3, 6, goals=0, mean_cost=99.0)
    assert policy.decide(policy.initial_state(0, 0), bad).state.task_id == 6
