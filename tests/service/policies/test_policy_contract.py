"""The contract every registered policy keeps (base.py), run over every entry of POLICIES.

A new policy joins this suite by its registry line; it must also say below where a swap
into a running run puts it, so that choice is made on purpose.
"""

import copy
import dataclasses
import json
from typing import Any

import numpy as np
import pytest
from policy_helpers import THESIS, build_outcome
from pydantic import TypeAdapter

from schemas.policy import PolicySpec
from service.policies import (
    POLICIES,
    BasePolicy,
    CurriculumContext,
    Decision,
    EpochOutcome,
    PolicyState,
    make_policy,
    policy_class,
)

SPECS = TypeAdapter(PolicySpec)
CONTEXTS = [THESIS, dataclasses.replace(THESIS, target_task=3, seed=5)]
"""The main curriculum, and a run whose target sits below the curriculum's last task."""

SWAP_IN: dict[str, Any] = {
    "baseline": lambda start_task, start_epoch, target: target,
    "static": lambda start_task, start_epoch, target: min(
        sum(e <= start_epoch for e in [10, 20, 40, 100, 300, 700]), target
    ),
    "adaptive": lambda start_task, start_epoch, target: start_task,
    "distribution": lambda start_task, start_epoch, target: start_task,
    "threshold": lambda start_task, start_epoch, target: start_task,
}
"""kind -> the task `initial_state(start_task, start_epoch)` must give (default params)."""

kinds = pytest.mark.parametrize("kind", sorted(POLICIES))
contexts = pytest.mark.parametrize("context", CONTEXTS, ids=["target6", "target3"])


def new_policy(kind: str, context: CurriculumContext) -> BasePolicy[Any, Any]:
    return make_policy(SPECS.validate_python({"kind": kind}), context)


def mixed_outcome(epoch: int, task: int) -> EpochOutcome:
    """A varied but fixed stream: successes, failures, gaps, a stray task now and then."""
    rng = np.random.default_rng([42, epoch])
    kind = rng.integers(0, 6)
    if kind == 0:
        return build_outcome(epoch, task, goals=0, mean_cost=None, ma_return=None, ma_cost=None)
    if kind == 1:
        return build_outcome(epoch, max(task - 1, 0), ma_return=3.0, ma_cost=1.0)
    cost = float(rng.uniform(0, 8))
    return build_outcome(
        epoch,
        task,
        goals=int(rng.integers(0, 3)),
        mean_cost=cost,
        ma_return=float(10 - 10 * 0.9**epoch + rng.normal(0, 0.01)),
        ma_cost=cost,
        value_estimate=float(rng.uniform(0, 1)) if kind == 2 else 0.5,
    )


def trajectory(
    policy: BasePolicy[Any, Any], start_task: int = 0, start_epoch: int = 0, n: int = 400
) -> list[tuple[Any, EpochOutcome, Decision[Any]]]:
    """(state, outcome, decision) of each epoch, the teacher's way."""
    state = policy.initial_state(start_task, start_epoch)
    steps = []
    for epoch in range(start_epoch, start_epoch + n):
        outcome = mixed_outcome(epoch, state.task_id)
        decision = policy.decide(state, outcome)
        steps.append((state, outcome, decision))
        state = decision.state
    return steps


@kinds
def test_registered_under_its_kind(kind: str) -> None:
    cls = policy_class(kind)
    assert issubclass(cls, BasePolicy)
    assert issubclass(cls.State, PolicyState)
    assert kind in SWAP_IN, "say where a swap-in puts the new policy"


@kinds
@contexts
def test_state_round_trips_through_json(kind: str, context: CurriculumContext) -> None:
    policy = new_policy(kind, context)
    for _, _, decision in trajectory(policy):
        stored = json.loads(json.dumps(decision.state.model_dump(mode="json")))
        assert policy.load_state(stored) == decision.state
        json.dumps(policy.describe(decision.state))


@kinds
@contexts
def test_decide_does_not_mutate_its_input(kind: str, context: CurriculumContext) -> None:
    policy = new_policy(kind, context)
    state = policy.initial_state(1, 0)
    for epoch in range(300):
        before = copy.deepcopy(state.model_dump())
        outcome = mixed_outcome(epoch, state.task_id)
        decision = policy.decide(state, outcome)
        assert state.model_dump() == before
        assert decision.state is not state
        state = decision.state


@kinds
@contexts
def test_same_inputs_same_outputs(kind: str, context: CurriculumContext) -> None:
    first = [(d.state, d.reason) for _, _, d in trajectory(new_policy(kind, context))]
    again = [(d.state, d.reason) for _, _, d in trajectory(new_policy(kind, context))]
    assert first == again
    policy = new_policy(kind, context)
    for state, outcome, decision in trajectory(policy, n=100):
        assert policy.decide(state, outcome) == decision


@kinds
@contexts
@pytest.mark.parametrize(("start_task", "start_epoch"), [(0, 0), (2, 35), (3, 450)])
def test_tasks_stay_within_the_curriculum(
    kind: str, context: CurriculumContext, start_task: int, start_epoch: int
) -> None:
    policy = new_policy(kind, context)
    start_task = min(start_task, context.target_task)
    for _, _, decision in trajectory(policy, start_task, start_epoch):
        assert 0 <= decision.state.task_id <= context.target_task
        assert isinstance(decision.reason, str)
        assert 0 < len(decision.reason) <= 200


@kinds
@contexts
@pytest.mark.parametrize(("start_task", "start_epoch"), [(0, 0), (1, 15), (2, 150), (3, 800)])
def test_initial_state_for_a_swap_in(
    kind: str, context: CurriculumContext, start_task: int, start_epoch: int
) -> None:
    state = new_policy(kind, context).initial_state(start_task, start_epoch)
    assert state.task_id == SWAP_IN[kind](start_task, start_epoch, context.target_task)


@kinds
@contexts
def test_never_above_target(kind: str, context: CurriculumContext) -> None:
    policy = new_policy(kind, context)
    state = policy.initial_state(context.target_task + 5, 10_000)
    assert state.task_id <= context.target_task

    def easy(epoch: int, task: int) -> EpochOutcome:
        return build_outcome(epoch, task, goals=5, mean_cost=0.0, ma_return=1.0, ma_cost=0.0)

    state, seen = policy.initial_state(0, 0), set()
    for epoch in range(2000):
        state = policy.decide(state, easy(epoch, state.task_id)).state
        seen.add(state.task_id)
    assert max(seen) == context.target_task  # it got there, and never past it
