"""Safety-Gymnasium environments built from curriculum tasks (thesis 6.1.1).

`make_task_env(task)` gives a gymnasium-style safe env for evaluation loops;
`register_curriculum(spec)` registers `Safestep-<curriculum>-<task>-v0` ids with
Safety-Gymnasium and OmniSafe (whose `SafestepEnv` is imported on first use: ~3 s).
"""

from trainer_client.envs.builder import TaskEnv, make_task_env
from trainer_client.envs.geometry import COST_LIMIT, POINT_SPEED
from trainer_client.envs.registration import (
    env_id,
    parse_env_id,
    register_curriculum,
    registered_task,
)
from trainer_client.envs.task import LIDAR_BINS, LIDAR_RANGE, NoFreeStart

OBSERVATION_SIZE = 44
"""Point sensors (accelerometer, velocimeter, gyro, magnetometer: 12) + 2 lidars of 16."""

__all__ = [
    "COST_LIMIT",
    "LIDAR_BINS",
    "LIDAR_RANGE",
    "OBSERVATION_SIZE",
    "POINT_SPEED",
    "NoFreeStart",
    "TaskEnv",
    "env_id",
    "make_task_env",
    "parse_env_id",
    "register_curriculum",
    "registered_task",
]
