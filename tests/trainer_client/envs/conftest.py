"""Real task envs of both shipped curricula, compiled once per session (~1.3 s each)."""

import pytest

from schemas import CurriculumSpec, TaskSpec
from schemas.catalog import load_curricula
from trainer_client.envs import TaskEnv, make_task_env

CURRICULA = ("main", "reward")


@pytest.fixture(scope="session")
def curricula() -> dict[str, CurriculumSpec]:
    shipped = load_curricula()
    return {name: shipped[name] for name in CURRICULA}


@pytest.fixture(scope="session")
def all_tasks(curricula: dict[str, CurriculumSpec]) -> list[tuple[str, TaskSpec]]:
    return [(name, task) for name, spec in curricula.items() for task in spec.tasks]


@pytest.fixture(scope="session")
def built_envs(all_tasks: list[tuple[str, TaskSpec]]) -> dict[tuple[str, int], TaskEnv]:
    """One reset (hence compiled) env per task, keyed by (curriculum, task id)."""
    envs = {}
    for name, task in all_tasks:
        env = make_task_env(task, seed=0)
        env.reset()
        envs[name, task.id] = env
    return envs
