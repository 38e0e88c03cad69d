"""Curriculum task ids in Safety-Gymnasium's and OmniSafe's registries, and OmniSafe's wrappers."""

import numpy as np
import pytest
import torch

from schemas import CurriculumSpec
from trainer_client.compat import import_omnisafe, import_safety_gymnasium
from trainer_client.envs import env_id, parse_env_id, register_curriculum, registered_task

omnisafe = import_omnisafe()
from omnisafe.adapter import OnPolicyAdapter  # noqa: E402
from omnisafe.envs.core import make, support_envs  # noqa: E402
from omnisafe.envs.wrapper import ActionScale, AutoReset, ObsNormalize, Unsqueeze  # noqa: E402
from omnisafe.utils.config import get_default_kwargs_yaml  # noqa: E402

CPU = torch.device("cpu")
HAZARD_LIDAR = slice(28, 44)


@pytest.fixture(scope="module")
def ids(curricula: dict[str, CurriculumSpec]) -> dict[str, list[str]]:
    return {name: register_curriculum(spec) for name, spec in curricula.items()}


def wrapped(id_: str) -> object:
    """Our CMDP in the wrappers OmniSafe's on-policy adapter puts around a single env."""
    env = make(id_, num_envs=1, device=CPU)
    env = ObsNormalize(AutoReset(env, device=CPU), device=CPU)
    return Unsqueeze(ActionScale(env, low=-1.0, high=1.0, device=CPU), device=CPU)


def test_every_task_is_registered_in_both_registries(ids, curricula) -> None:
    from gymnasium.envs.registration import registry

    safe_registry = import_safety_gymnasium("utils.registration").safe_registry
    for name, spec in curricula.items():
        assert ids[name] == [env_id(name, task.id) for task in spec.tasks]
        for task, id_ in zip(spec.tasks, ids[name], strict=True):
            assert parse_env_id(id_) == (name, task.id)
            assert id_ in safe_registry and id_ in support_envs()
            assert registry[id_].max_episode_steps == task.layout.episode_length
            assert registered_task(id_) == task
    assert register_curriculum(curricula["main"]) == ids["main"]  # idempotent


def test_safety_gymnasium_make_builds_the_registered_task(ids) -> None:
    env = import_safety_gymnasium().make(ids["main"][6])
    obs, _ = env.reset(seed=0)
    assert obs.shape == (44,)
    assert env.unwrapped.task.hazards.num == 18


def test_omnisafe_adapter_builds_it_and_set_task_reaches_it_through_the_wrappers(
    ids, curricula
) -> None:
    cfgs = get_default_kwargs_yaml("PPOLag", ids["main"][0], "on-policy")
    adapter = OnPolicyAdapter(ids["main"][0], 1, 0, cfgs)
    start = {"start": (2.875, 0.0, np.pi)}
    _, info = adapter.reset(options=start)
    assert not info["original_obs"][0, HAZARD_LIDAR].any()  # task 0 has no hazards

    target = curricula["main"].tasks[6]
    adapter._env.set_task(target)
    assert adapter._env.current_task == target
    obs, info = adapter.reset(options=start)
    assert obs.shape == (1, 44)
    assert info["original_obs"][0, HAZARD_LIDAR].max() > 0
    obs, reward, cost, _, _, info = adapter.step(torch.zeros(1, 2))
    assert [t.dtype for t in (obs, reward, cost)] == [torch.float32] * 3
    assert info["goal_met"] is False


def test_goal_and_truncation_reach_the_trainer_through_auto_reset(ids, curricula) -> None:
    env = wrapped(ids["main"][0])
    env.reset(options={"start": (0.8, 0.0, np.pi)})
    for _ in range(200):
        _, _, _, terminated, truncated, info = env.step(torch.tensor([[1.0, 0.0]]))
        if terminated or truncated:
            break
    assert bool(terminated) and not bool(truncated)
    assert info["final_info"]["goal_met"] is True  # AutoReset moved the goal step's info

    reach = curricula["main"].tasks[0]
    short = reach.model_copy(
        update={"layout": reach.layout.model_copy(update={"episode_length": 3})}
    )
    env.set_task(short)
    env.reset()
    truncations = [bool(env.step(torch.zeros(1, 2))[4]) for _ in range(6)]
    assert truncations == [False, False, True] * 2


def test_more_than_one_env_per_instance_is_refused(ids) -> None:
    with pytest.raises(ValueError, match="num_envs"):
        make(ids["main"][0], num_envs=2, device=CPU)
