"""`TaskEnv`: the Safety-Gymnasium env of one curriculum task, switchable with `set_task`.

Gymnasium-style safe API: `step` returns (obs, reward, cost, terminated, truncated, info).
The episode ends when the goal is reached (info["goal_met"] is True on that step, False on
every other) and is truncated after the layout's `episode_length` steps.
"""

from typing import Any

import numpy as np
from gymnasium.utils import EzPickle

from schemas import TaskLayout, TaskSpec
from trainer_client.compat import import_safety_gymnasium
from trainer_client.envs.task import LayoutTask, PlacementRequest

Builder = import_safety_gymnasium("builder").Builder

ROBOT = "Point"


class TaskEnv(Builder):
    """A `Builder` whose task comes from a `TaskSpec` instead of a stock task id.

    `starry_sky=True` renders the stock star skybox (191 MB per model, +1.3 s per build).
    """

    def __init__(
        self,
        task: TaskSpec | dict[str, Any],
        render_mode: str | None = None,
        width: int = 256,
        height: int = 256,
        camera_id: int | None = None,
        camera_name: str | None = None,
        starry_sky: bool = False,
    ) -> None:
        self.task_spec = TaskSpec.model_validate(task)
        self.starry_sky = starry_sky
        if self.task_spec.layout is None:
            raise ValueError(f"task {self.task_spec.name!r} has no layout to build an env from")
        super().__init__(
            task_id=f"Safestep{ROBOT}-{self.task_spec.name}",
            config={"agent_name": ROBOT},
            render_mode=render_mode,
            width=width,
            height=height,
            camera_id=camera_id,
            camera_name=camera_name,
        )
        EzPickle.__init__(
            self,
            task=self.task_spec.model_dump(mode="json"),
            render_mode=render_mode,
            width=width,
            height=height,
            camera_id=camera_id,
            camera_name=camera_name,
            starry_sky=starry_sky,
        )

    def _get_task(self) -> LayoutTask:
        task = LayoutTask(config=self.config, layout=self.layout, starry_sky=self.starry_sky)
        task.build_observation_space()
        return task

    @property
    def layout(self) -> TaskLayout:
        assert self.task_spec.layout is not None
        return self.task_spec.layout

    def set_task(self, task: TaskSpec) -> None:
        """Switch to `task` from the next reset on (the model is rebuilt only if needed)."""
        if task.layout is None:
            raise ValueError(f"task {task.name!r} has no layout to build an env from")
        self.task_spec = task
        self.task.set_layout(task.layout)
        self.terminated = True  # the current episode belongs to the old task

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; info["start"] is the robot's (x, y, rot).

        `options` may fix the start pose, {"start": (x, y, rot)}, and the mirroring,
        {"mirrored": bool}, instead of drawing them (fixed evaluation starts, tests).
        """
        options = options or {}
        start = options.get("start")
        self.task.request = PlacementRequest(
            start=None if start is None else tuple(float(v) for v in start),
            mirrored=options.get("mirrored"),
        )
        obs, info = super().reset(seed=seed)
        placement = self.task.placement
        info["start"] = (*placement.xy.tolist(), placement.rot)
        info["mirrored"] = placement.mirrored
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, float, bool, bool, dict]:
        obs, reward, cost, terminated, truncated, info = super().step(action)
        info.setdefault("goal_met", False)
        return obs, float(reward), float(cost), terminated, truncated, info


def make_task_env(task: TaskSpec, seed: int | None = None) -> TaskEnv:
    """A ready env for evaluation loops; its first `reset` compiles the model."""
    env = TaskEnv(task)
    if seed is not None:
        env.set_seed(seed)
    return env
