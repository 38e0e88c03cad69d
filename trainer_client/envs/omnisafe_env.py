"""`SafestepEnv`: a curriculum task as an OmniSafe `CMDP`, for every safestep env id.

OmniSafe's adapters wrap it (AutoReset, ObsNormalize, ActionScale, Unsqueeze...); those
wrappers forward unknown attributes, so `set_task(task)` and `current_task` are reachable
from the outermost wrapper. The env truncates at the layout's `episode_length` itself
(`need_time_limit_wrapper` is False), so a task switch that changes the length cannot
disagree with a wrapper built for the first task. One env per instance (`num_envs=1`).
"""

from typing import Any, ClassVar

import numpy as np
import torch

from schemas import TaskSpec
from trainer_client.compat import import_omnisafe
from trainer_client.envs.builder import TaskEnv
from trainer_client.envs.registration import registered_task

_core = import_omnisafe("envs.core")
CMDP, env_register = _core.CMDP, _core.env_register


@env_register
class SafestepEnv(CMDP):
    """A `TaskEnv` with torch tensors in and out; `set_task` switches the layout."""

    _support_envs: ClassVar[list[str]] = []
    need_auto_reset_wrapper = True
    need_time_limit_wrapper = False

    @classmethod
    def support(cls, env_id: str) -> None:
        """Add an env id (OmniSafe's registry holds this very list, so it sees new ids)."""
        if env_id not in cls._support_envs:
            cls._support_envs.append(env_id)

    def __init__(
        self,
        env_id: str,
        num_envs: int = 1,
        device: torch.device | str = "cpu",
        **kwargs: Any,
    ) -> None:
        super().__init__(env_id)
        if num_envs != 1:
            raise ValueError(f"SafestepEnv runs one env per instance, got num_envs={num_envs}")
        self._num_envs = 1
        self._device = torch.device(device)
        self._env = TaskEnv(registered_task(env_id), **kwargs)
        self._action_space = self._env.action_space
        self._observation_space = self._env.observation_space
        self._metadata = self._env.metadata

    @property
    def current_task(self) -> TaskSpec:
        """The task the env runs (the registered one until `set_task`)."""
        return self._env.task_spec

    @property
    def max_episode_steps(self) -> int:
        return self._env.layout.episode_length

    def set_task(self, task: TaskSpec) -> None:
        """Switch to `task`; call `reset` next (stepping first raises)."""
        self._env.set_task(task)

    def step(
        self, action: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        obs, reward, cost, terminated, truncated, info = self._env.step(
            action.detach().cpu().numpy()
        )
        return (
            *(self._tensor(x) for x in (obs, reward, cost, terminated, truncated)),
            info,
        )

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[torch.Tensor, dict[str, Any]]:
        obs, info = self._env.reset(seed=seed, options=options)
        return self._tensor(obs), info

    def set_seed(self, seed: int) -> None:
        self._env.set_seed(seed)

    def render(self) -> Any:
        return self._env.render()

    def close(self) -> None:
        self._env.close()

    def _tensor(self, value: np.ndarray | float | bool) -> torch.Tensor:
        return torch.as_tensor(value, dtype=torch.float32, device=self._device)
