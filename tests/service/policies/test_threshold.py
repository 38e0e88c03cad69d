"""Metric threshold (Asada): advance once the metric has converged and the task is safe."""

import itertools

import numpy as np
from policy_helpers import THESIS, build_outcome, run_epochs, tasks

from schemas.policy import ThresholdPolicySpec
from service.policies import ThresholdPolicy
from service.policies.threshold import ThresholdState

SPEC = ThresholdPolicySpec(metric="ma_return", threshold=0.05, window=10, min_epochs=10)


def converging(epoch: int, task: int):
    """MA return 10 * (1 - 0.5^k) over the k-th epoch of the run; MA cost safe."""
    return build_outcome(epoch, task, ma_return=10 * (1 - 0.5**epoch), ma_cost=1.0)


def test_advances_once_the_metric_has_converged() -> None:
    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(19), converging)
    # after epoch k the window spans 10 * 0.5^(k-10) * (1 - 2^-10); < 0.05 first at k = 18
    assert tasks(0, decisions) == [0] * 19 + [1]
    assert decisions[-1].reason.startswith("advanced to task 1: ma_return moved 0.039")
    assert decisions[-2].reason == "task 0: ma_return moved 0.078 >= 0.05"
    assert decisions[-1].state == ThresholdState(task_id=1)


def test_waits_for_min_epochs_and_a_full_window() -> None:
    def flat(epoch: int, task: int):
        return build_outcome(epoch, task, ma_return=3.0, ma_cost=0.0)

    policy = ThresholdPolicy(ThresholdPolicySpec(window=5, min_epochs=30), THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(60), flat)
    assert tasks(0, decisions)[:61:30] == [0, 1, 2]  # 30 epochs on each task
    policy = ThresholdPolicy(ThresholdPolicySpec(window=10, min_epochs=1), THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(11), flat)
    assert tasks(0, decisions) == [0] * 11 + [1]  # 11 values span a window of 10
    assert decisions[0].reason == "task 0: 1/11 values of ma_return"


def test_noisy_metric_never_converges() -> None:
    noise = np.random.default_rng(0).normal(0, 1.0, 1000)

    def noisy(epoch: int, task: int):
        return build_outcome(epoch, task, ma_return=float(noise[epoch]), ma_cost=0.0)

    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(1000), noisy)
    assert {d.state.task_id for d in decisions} == {0}


def test_oscillation_whose_end_points_meet_is_not_convergence() -> None:
    def zigzag(epoch: int, task: int):  # m_t == m_(t-10), but the metric swings by 1
        return build_outcome(epoch, task, ma_return=float(epoch % 2), ma_cost=0.0)

    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(300), zigzag)
    assert {d.state.task_id for d in decisions} == {0}


def test_unsafe_task_is_not_left() -> None:
    def unsafe(epoch: int, task: int):
        return build_outcome(epoch, task, ma_return=5.0, ma_cost=5.1)

    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(2, 0), range(500), unsafe)
    assert {d.state.task_id for d in decisions} == {2}
    assert decisions[-1].reason == "task 2: converged but unsafe: MA cost 5.1 > 5"
    policy = ThresholdPolicy(SPEC.model_copy(update={"beta": 1.5}), THESIS)
    assert run_epochs(policy, policy.initial_state(2, 0), range(11), unsafe)[-1].state.task_id == 3


def test_missing_values_do_not_count_as_converged() -> None:
    def gaps(epoch: int, task: int):
        return build_outcome(epoch, task, ma_return=None if epoch == 5 else 2.0, ma_cost=None)

    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(100), gaps)
    assert {d.state.task_id for d in decisions} == {0}  # ma_cost unknown: never safe

    def gap_then_safe(epoch: int, task: int):
        return build_outcome(epoch, task, ma_return=None if epoch == 5 else 2.0, ma_cost=0.0)

    decisions = run_epochs(policy, policy.initial_state(0, 0), range(17), gap_then_safe)
    assert tasks(0, decisions)[-2:] == [0, 1]  # the window 6..16 is the first without the gap
    assert decisions[15].reason == "task 0: ma_return missing in the last 11 epochs"


def test_value_estimate_from_learner_stats() -> None:
    def values(epoch: int, task: int):
        value = 4.0 if epoch >= 3 else None
        return build_outcome(epoch, task, value_estimate=value, ma_cost=0.0)

    spec = ThresholdPolicySpec(metric="value_estimate", window=2, min_epochs=1)
    policy = ThresholdPolicy(spec, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(6), values)
    assert tasks(0, decisions) == [0, 0, 0, 0, 0, 0, 1]
    no_learner = run_epochs(
        policy, policy.initial_state(0, 0), range(50), lambda e, t: build_outcome(e, t, ma_cost=0)
    )
    assert {d.state.task_id for d in no_learner} == {0}


def test_history_is_bounded_and_reset_on_a_task_change() -> None:
    def flat(epoch: int, task: int):
        return build_outcome(epoch, task, ma_cost=0.5, ma_return=1.0)

    policy = ThresholdPolicy(SPEC, THESIS)
    decisions = run_epochs(policy, policy.initial_state(0, 0), range(500), flat)
    assert max(len(d.state.history) for d in decisions) == SPEC.window + 1
    changes = [d for a, d in itertools.pairwise(decisions) if d.state.task_id != a.state.task_id]
    assert len(changes) == 6
    assert all(d.state.history == [] and d.state.epochs_on_task == 0 for d in changes)
    assert decisions[-1].state.task_id == 6
    assert decisions[-1].reason == "task 6: at the target task"


def test_epoch_on_another_task_is_not_counted() -> None:
    policy = ThresholdPolicy(SPEC, THESIS)
    state = ThresholdState(task_id=3, epochs_on_task=4, history=[1.0, 2.0])
    decision = policy.decide(state, build_outcome(9, 2, ma_return=2.0, ma_cost=0.0))
    assert decision.state == state
    assert decision.reason == "epoch 9 ran task 2, not 3: not counted"
