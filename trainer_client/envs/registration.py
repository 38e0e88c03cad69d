"""Env ids for curriculum tasks, registered with Safety-Gymnasium and OmniSafe.

An id names a curriculum and a task: `Safestep-<curriculum>-<task id>-v0`. The registry
entry holds the task's spec as data, so building an env needs nothing but the id.
"""

import re
from typing import Any

from schemas import CurriculumSpec, TaskSpec
from trainer_client.compat import import_safety_gymnasium

ENTRY_POINT = "trainer_client.envs.builder:TaskEnv"
_ID = re.compile(r"^Safestep-(?P<curriculum>[A-Za-z0-9_.-]+)-(?P<task>\d+)-v0$")


def env_id(curriculum_name: str, task_id: int) -> str:
    """The env id of task `task_id` of curriculum `curriculum_name`."""
    return f"Safestep-{curriculum_name}-{task_id}-v0"


def parse_env_id(id_: str) -> tuple[str, int]:
    """(curriculum name, task id) of an env id made by `env_id`."""
    match = _ID.match(id_)
    if match is None:
        raise ValueError(f"{id_!r} is not a safestep env id like {env_id('main', 0)!r}")
    return match["curriculum"], int(match["task"])


def register_curriculum(spec: CurriculumSpec) -> list[str]:
    """Register every task of `spec` (Safety-Gymnasium and OmniSafe); returns their ids.

    Idempotent; a task whose spec changed is registered again with the new spec.
    """
    from trainer_client.envs.omnisafe_env import SafestepEnv  # imports omnisafe (~3 s)

    ids = []
    for task in spec.tasks:
        id_ = env_id(spec.name, task.id)
        _register_safety_gymnasium(id_, task)
        SafestepEnv.support(id_)
        ids.append(id_)
    return ids


def registered_task(id_: str) -> TaskSpec:
    """The task spec a registered env id builds."""
    gymnasium_spec = _gymnasium_registry().get(id_)
    if gymnasium_spec is None or gymnasium_spec.entry_point != ENTRY_POINT:
        raise KeyError(f"{id_!r} is not registered; call register_curriculum first")
    return TaskSpec.model_validate(gymnasium_spec.kwargs["task"])


def _register_safety_gymnasium(id_: str, task: TaskSpec) -> None:
    if task.layout is None:
        raise ValueError(f"task {task.name!r} has no layout to build an env from")
    kwargs: dict[str, Any] = {"task": task.model_dump(mode="json")}
    existing = _gymnasium_registry().get(id_)
    if existing is not None and existing.kwargs == kwargs:
        return
    import_safety_gymnasium().register(
        id=id_,
        entry_point=ENTRY_POINT,
        kwargs=kwargs,
        max_episode_steps=task.layout.episode_length,
    )


def _gymnasium_registry() -> dict[str, Any]:
    from gymnasium.envs.registration import registry

    return registry
