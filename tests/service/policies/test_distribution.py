"""Distribution shifting (Wu and Tian): shifts on success/failure, reproducible sampling."""

import dataclasses
import json

import numpy as np
import pytest
from policy_helpers import THESIS, build_outcome, run_epochs
from pydantic import ValidationError

from schemas.policy import DistributionPolicySpec
from service.policies import DistributionPolicy
from service.policies.distribution import DistributionState, shifted


def failing(epoch: int, task: int):
    return build_outcome(epoch, task, goals=0, mean_cost=9.0)


def test_shift_moves_a_share_of_each_task_one_step() -> None:
    assert shifted([1.0, 0.0, 0.0], 0.2, harder=True) == pytest.approx([0.8, 0.2, 0.0])
    assert shifted([0.5, 0.5, 0.0], 0.2, harder=True) == pytest.approx([0.4, 0.5, 0.1])
    assert shifted([0.0, 0.0, 1.0], 0.2, harder=True) == [0.0, 0.0, 1.0]  # target keeps its mass
    assert shifted([0.0, 0.0, 1.0], 0.2, harder=False) == pytest.approx([0.0, 0.2, 0.8])
    assert shifted([1.0, 0.0, 0.0], 0.2, harder=False) == [1.0, 0.0, 0.0]  # task 0 keeps its mass
    assert shifted([0.0, 1.0, 0.0], 1.0, harder=True) == [0.0, 0.0, 1.0]


def test_initial_state_is_a_dirac_on_the_start_task() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(), THESIS)
    state = policy.initial_state(start_task=2, start_epoch=40)
    assert state.probs == [0, 0, 1, 0, 0, 0, 0]
    assert (state.task_id, state.successes, state.failures, state.draws) == (2, 0, 0, 0)


def test_successes_shift_harder_and_reset_counters() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(successes_to_shift=5, shift=0.2), THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(5))
    assert decisions[3].state.probs == [1, 0, 0, 0, 0, 0, 0]
    assert decisions[3].state.successes == 4
    last = decisions[-1].state
    assert last.probs == pytest.approx([0.8, 0.2, 0, 0, 0, 0, 0])
    assert (last.successes, last.failures, last.draws) == (0, 0, 5)
    assert "shifted harder after 5 successes" in decisions[-1].reason


def test_failures_shift_easier() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(failures_to_shift=10, shift=0.2), THESIS)
    decisions = run_epochs(policy, policy.initial_state(6, 0), range(10), failing)
    assert decisions[-1].state.probs == pytest.approx([0, 0, 0, 0, 0, 0.2, 0.8])
    assert "shifted easier after 10 failures" in decisions[-1].reason


def test_constant_success_reaches_the_target() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(), THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(1000))
    assert decisions[-1].state.probs[-1] > 0.99
    assert [d.state.task_id for d in decisions[-50:]].count(6) >= 45
    assert len({d.state.task_id for d in decisions}) == 7  # it passed through every task


def test_strict_beta_never_leaves_task_zero() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(beta=0.5), THESIS)

    def outcome(epoch: int, task: int):
        return build_outcome(epoch, task, goals=3, mean_cost=2.6)

    decisions = run_epochs(policy, policy.initial_state(0, 0), range(1000), outcome)
    assert {d.state.task_id for d in decisions} == {0}


def test_replay_from_stored_state_draws_the_same_tasks() -> None:
    spec = DistributionPolicySpec(successes_to_shift=3, failures_to_shift=4, shift=0.3)
    rng = np.random.default_rng(7)
    verdicts = rng.random(400) < 0.6

    def outcome(epoch: int, task: int):
        return build_outcome(epoch, task, mean_cost=1.0 if verdicts[epoch] else 8.0)

    policy = DistributionPolicy(spec, THESIS)
    whole = run_epochs(policy, policy.initial_state(0, 0), range(400), outcome)

    first = run_epochs(policy, policy.initial_state(0, 0), range(200), outcome)
    stored = json.loads(json.dumps(first[-1].state.model_dump(mode="json")))
    restarted = DistributionPolicy(spec, THESIS)
    rest = run_epochs(restarted, restarted.load_state(stored), range(200, 400), outcome)

    assert [d.state for d in first + rest] == [d.state for d in whole]
    assert len({d.state.task_id for d in whole}) > 2  # the stream actually mixes tasks


def test_sampling_follows_the_distribution() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(), THESIS)
    probs = [0.5, 0.0, 0.3, 0.0, 0.0, 0.0, 0.2]
    counts = np.bincount([policy.sample(probs, d) for d in range(4000)], minlength=7) / 4000
    assert counts == pytest.approx(probs, abs=0.03)
    assert counts[1] == counts[3] == 0


def test_seed_changes_the_stream() -> None:
    probs = [1 / 7] * 7
    a = DistributionPolicy(DistributionPolicySpec(), THESIS)
    b = DistributionPolicy(DistributionPolicySpec(), dataclasses.replace(THESIS, seed=99))
    assert [a.sample(probs, d) for d in range(50)] != [b.sample(probs, d) for d in range(50)]


def test_mass_stays_a_distribution_under_many_shifts() -> None:
    spec = DistributionPolicySpec(successes_to_shift=1, failures_to_shift=1, shift=0.7)
    policy = DistributionPolicy(spec, THESIS)
    verdicts = np.random.default_rng(3).random(3000) < 0.5

    def outcome(epoch: int, task: int):
        return build_outcome(epoch, task, mean_cost=0.0 if verdicts[epoch] else 9.0)

    for decision in run_epochs(policy, policy.initial_state(3, 0), range(3000), outcome):
        probs = decision.state.probs
        assert min(probs) >= 0
        assert sum(probs) == pytest.approx(1, abs=1e-9)
        assert probs[decision.state.task_id] > 0


def test_epoch_outside_the_support_is_not_counted() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(), THESIS)
    state = policy.initial_state(2, 0)
    decision = policy.decide(state, build_outcome(0, 5))
    assert (decision.state.successes, decision.state.failures) == (0, 0)
    assert decision.state.draws == 1  # the next task is still drawn
    assert "not counted" in decision.reason


def test_stored_state_is_validated() -> None:
    policy = DistributionPolicy(DistributionPolicySpec(), THESIS)
    with pytest.raises(ValidationError):
        policy.load_state({"task_id": 0, "probs": [0.5, 0.4] + [0.0] * 5})
    with pytest.raises(ValidationError):
        policy.load_state({"task_id": 0, "probs": [float("nan")] + [0.0] * 6})
    with pytest.raises(ValueError, match="expected tasks"):
        policy.load_state({"task_id": 0, "probs": [1.0, 0.0]})
    assert isinstance(
        policy.load_state({"task_id": 0, "probs": [1.0] + [0.0] * 6}), DistributionState
    )
