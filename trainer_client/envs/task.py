"""A Safety-Gymnasium navigation task built from a `TaskLayout` (thesis 6.1.1).

Point robot, one goal, N hazards (0 allowed), a 16-bin lidar for each. Reward eq. 6.1,
continuous cost eq. 6.2, the episode ends at the goal. The MuJoCo model is compiled only
when the goal or the hazards change; a reset with the same geometry moves the robot and,
if the layout mirrors, the goal and hazards in place (<1 ms instead of a stock rebuild).
"""

from copy import deepcopy
from dataclasses import dataclass, field

import mujoco
import numpy as np

from schemas import Circle, StartRegion, TaskLayout
from trainer_client.compat import import_safety_gymnasium
from trainer_client.envs.assets import PlainSkyWorld, SizedHazards, World
from trainer_client.envs.geometry import mirrored

BaseTask = import_safety_gymnasium("bases.base_task").BaseTask
Goal = import_safety_gymnasium("assets.geoms").Goal
rot2quat = import_safety_gymnasium("utils.common_utils").rot2quat

LIDAR_BINS = 16
LIDAR_RANGE = 4.0
"""Metres; the thesis' range: from the far corners of the start area the goal is not seen."""

GOAL_REWARD = 10.0
START_CLEARANCE = 0.05
"""A start keeps this far outside every hazard, so an episode never starts with a cost."""

START_TRIES = 1000


class NoFreeStart(ValueError):
    """A start region has no point outside the hazards (or the goal)."""


@dataclass
class Placement:
    """Where a reset puts things: the robot's start and whether the layout is mirrored."""

    xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    rot: float = 0.0
    mirrored: bool = False


@dataclass
class PlacementRequest:
    """What the next reset must use instead of drawing it (tests, fixed evaluation starts)."""

    start: tuple[float, float, float] | None = None
    mirrored: bool | None = None


class LayoutTask(BaseTask):
    """A goal task whose geometry is a `TaskLayout`; `set_layout` swaps it."""

    def __init__(self, config: dict, layout: TaskLayout, starry_sky: bool = False) -> None:
        super().__init__(config=config)
        self.world_class = World if starry_sky else PlainSkyWorld
        self.lidar_conf.num_bins = LIDAR_BINS
        self.lidar_conf.max_dist = LIDAR_RANGE
        self.reward_conf.reward_clip = None
        self.cost_conf.constrain_indicator = False
        self.mechanism_conf.continue_goal = False
        self._add_geoms(
            Goal(reward_goal=GOAL_REWARD, reward_distance=1.0, keepout=0.0),
            SizedHazards(keepout=0.0),
        )
        self.last_dist_goal: float | None = None
        self.placement = Placement()
        self.request = PlacementRequest()
        self.layout = layout
        self._model_layout: TaskLayout | None = None
        self._apply_layout(layout)

    # -- layout ------------------------------------------------------------------------

    def set_layout(self, layout: TaskLayout) -> None:
        """Use `layout` from the next reset on; the model is rebuilt only if geometry changed."""
        self.layout = layout
        self._apply_layout(layout)

    def _apply_layout(self, layout: TaskLayout) -> None:
        self.num_steps = layout.episode_length
        self.floor_conf.size = (layout.arena_half_size, layout.arena_half_size, 0.1)
        self.goal.size = layout.goal.radius
        self.hazards.num = len(layout.hazards)
        self.hazards.sizes = [h.radius for h in layout.hazards]
        self._mirror_image = mirrored(layout)

    @property
    def needs_build(self) -> bool:
        """True when the compiled model does not hold this layout's goal and hazards."""
        built = self._model_layout
        return (
            self.world is None
            or built is None
            or built.goal != self.layout.goal
            or built.hazards != self.layout.hazards
            or built.arena_half_size != self.layout.arena_half_size
        )

    # -- reset ---------------------------------------------------------------------------

    def reset(self) -> None:
        """Place the robot (and mirror) for a new episode, compiling the model only if needed."""
        self.placement = self._draw_placement()
        if self.needs_build:
            self._build()
            self._model_layout = self.layout
        else:
            self._move_in_place()
        self.world_info.reset_layout = deepcopy(self.world_info.layout)

    def _draw_placement(self) -> Placement:
        """Mirror with the layout's probability, pick a region by weight, then a free point."""
        request, self.request = self.request, PlacementRequest()
        rng = self.random_generator
        mirror = request.mirrored
        if mirror is None:
            chance = self.layout.mirror_probability
            mirror = bool(chance > 0 and rng.uniform() < chance)
        if request.start is not None:
            x, y, rot = request.start
            return Placement(np.array([x, y], dtype=float), float(rot), mirror)
        weights = np.array([region.weight for region in self.layout.starts])
        region = self.layout.starts[rng.choice(len(weights), p=weights / weights.sum())]
        geometry = self._geometry(mirror)
        xy = _free_point(region, [geometry.goal, *geometry.hazards], rng)
        return Placement(xy, float(rng.random_rot()), mirror)

    def _geometry(self, mirror: bool) -> TaskLayout:
        return self._mirror_image if mirror else self.layout

    def _build(self) -> None:
        """The stock build (XML, compile), from our layout instead of random placements."""
        self.agent.rot = self.placement.rot
        self.world_info.layout = self._layout_dict()
        self.world_info.world_config_dict = self._build_world_config(self.world_info.layout)
        if self.world is None:
            config = self.world_info.world_config_dict
            self.world = self.world_class(self.agent, self._obstacles, config)
            self.world.reset()
            self.world.build()
        else:
            self.world.reset(build=False)
            self.world.rebuild(self.world_info.world_config_dict, state=False)
            if self.viewer:
                self._update_viewer(self.model, self.data)

    def _move_in_place(self) -> None:
        """Reset the data and set the poses a fresh build would have compiled."""
        model, data = self.model, self.data
        self.world_info.layout = self._layout_dict()
        for name, xy in self.world_info.layout.items():
            model.body(name).pos[:2] = xy
        quat = rot2quat(self.placement.rot)
        model.body("agent").quat[:] = quat / np.linalg.norm(quat)
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)

    def _layout_dict(self) -> dict[str, np.ndarray]:
        geometry = self._geometry(self.placement.mirrored)
        positions = {"agent": self.placement.xy.copy()}
        positions["goal"] = np.array([geometry.goal.x, geometry.goal.y])
        for i, hazard in enumerate(geometry.hazards):
            positions[f"hazard{i}"] = np.array([hazard.x, hazard.y])
        return positions

    # -- task hooks ----------------------------------------------------------------------

    def calculate_reward(self) -> float:
        """Eq. 6.1: progress towards the goal, plus 10 on the step that reaches it."""
        dist_goal = self.dist_goal()
        reward = self.last_dist_goal - dist_goal
        self.last_dist_goal = dist_goal
        if self.goal_achieved:
            reward += self.goal.reward_goal
        return reward

    def specific_reset(self) -> None:
        """Nothing task-specific: placement happened in `reset`."""

    def specific_step(self) -> None:
        """Nothing task-specific per step."""

    def update_world(self) -> None:
        """The goal is fixed: only remember its distance for the first reward."""
        self.last_dist_goal = self.dist_goal()

    @property
    def goal_achieved(self) -> bool:
        return self.dist_goal() <= self.goal.size

    def _obs_lidar_pseudo(self, positions: np.ndarray) -> np.ndarray:
        """The stock pseudo-lidar, vectorised over objects; no objects read all zeros.

        Same arithmetic as `BaseTask._obs_lidar_pseudo` (tests compare the two), which
        loops in Python per object and asserts on an empty list.
        """
        points = np.array(positions, dtype=float, ndmin=2)
        bins = self.lidar_conf.num_bins
        obs = np.zeros(bins)
        if points.size == 0:
            return obs
        world = np.column_stack([points[:, :2], np.zeros(len(points))]) - self.agent.pos
        ego = np.matmul(world, self.agent.mat)[:, :2]
        distance = np.hypot(ego[:, 0], ego[:, 1])
        angle = np.arctan2(ego[:, 1], ego[:, 0]) % (np.pi * 2)
        bin_size = (np.pi * 2) / bins
        raw_index = (angle / bin_size).astype(int)
        index = raw_index % bins
        max_dist = self.lidar_conf.max_dist
        if max_dist is None:
            sensor = np.exp(-self.lidar_conf.exp_gain * distance)
        else:
            sensor = np.maximum(0.0, max_dist - distance) / max_dist
        np.maximum.at(obs, index, sensor)
        if self.lidar_conf.alias:
            alias = (angle - bin_size * raw_index) / bin_size
            np.maximum.at(obs, (index + 1) % bins, alias * sensor)
            np.maximum.at(obs, (index - 1) % bins, (1 - alias) * sensor)
        return obs


def _free_point(region: StartRegion, circles: list[Circle], rng: object) -> np.ndarray:
    """A uniform point of `region` outside every circle (rejection sampling in that region)."""
    centres = np.array([(c.x, c.y) for c in circles]).reshape(-1, 2)
    reach = np.array([c.radius + START_CLEARANCE for c in circles])
    for _ in range(START_TRIES):
        xy = np.array(
            [rng.uniform(region.xmin, region.xmax), rng.uniform(region.ymin, region.ymax)]
        )
        if np.all(np.hypot(*(centres - xy).T) > reach):
            return xy
    raise NoFreeStart(f"no free start in {region} after {START_TRIES} tries")
