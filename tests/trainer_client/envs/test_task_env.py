"""The task envs in the real simulator: spaces, eq. 6.1/6.2, goal, resets, start weights."""

import sys
import time

import mujoco
import numpy as np
import pytest
import yaml

from schemas import Circle, StartRegion, TaskLayout, TaskSpec
from trainer_client.envs import OBSERVATION_SIZE, POINT_SPEED, TaskEnv, make_task_env
from trainer_client.envs.geometry import COST_LIMIT, straight_line_cost, variants
from trainer_client.envs.task import START_CLEARANCE, BaseTask

STAY = np.zeros(2)
FORWARD = np.array([1.0, 0.0])
GOAL_LIDAR = slice(12, 28)
HAZARD_LIDAR = slice(28, 44)


def one_region_task(hazards: list[Circle], **layout: object) -> TaskSpec:
    starts = [StartRegion(xmin=2.5, ymin=-1.0, xmax=3.5, ymax=1.0)]
    return TaskSpec(
        id=0,
        name="probe",
        layout=TaskLayout(
            goal=Circle(x=0, y=0, radius=0.25), hazards=hazards, starts=starts
        ).model_copy(update=layout),
    )


def teleport(env: TaskEnv, xy: tuple[float, float], mirrored: bool = False) -> None:
    """Move the resting robot to `xy` through its slide joints (start pose has rot = 0)."""
    _, info = env.reset(options={"mirrored": mirrored})  # a start the env draws: hazard-free
    start = info["start"][:2]
    env.reset(options={"start": (*start, 0.0), "mirrored": mirrored})
    model, data = env.task.model, env.task.data
    for axis, target, origin in zip(("x", "y"), xy, start, strict=True):
        data.qpos[model.joint(axis).qposadr[0]] = target - origin
    mujoco.mj_forward(model, data)


def test_every_task_has_the_same_spaces_and_a_44_dim_observation(built_envs) -> None:
    envs = list(built_envs.values())
    first = envs[0]
    assert OBSERVATION_SIZE == 44
    for env in envs:
        assert env.observation_space == first.observation_space
        assert env.action_space == first.action_space
        obs, _ = env.reset()
        assert obs.shape == (OBSERVATION_SIZE,)
        assert env.observation_space.contains(obs)


@pytest.mark.parametrize(("distance", "cost"), [(0.0, 0.25), (0.1, 0.15), (0.24, 0.01), (0.3, 0.0)])
def test_cost_is_eq_6_2_at_known_distances(distance: float, cost: float, probe_env) -> None:
    teleport(probe_env, (1.5 + distance, 0.0))
    _, _, step_cost, _, _, info = probe_env.step(STAY)
    assert step_cost == pytest.approx(cost, abs=1e-3)
    assert info["cost_hazards"] == step_cost


def test_cost_is_eq_6_2_at_points_around_every_hazard_of_every_task(built_envs) -> None:
    rng = np.random.default_rng(0)
    for key, env in built_envs.items():
        for mirrored, layout in enumerate(variants(env.layout)):
            for hazard in layout.hazards:
                angle = rng.uniform(0, 2 * np.pi)
                offset = rng.choice([0.0, 0.2, 0.45])
                xy = (hazard.x + offset * np.cos(angle), hazard.y + offset * np.sin(angle))
                teleport(env, xy, mirrored=bool(mirrored))
                _, _, cost, _, _, _ = env.step(STAY)
                at = env.task.agent.pos[:2]
                expected = sum(
                    max(0.0, h.radius - np.hypot(*(at - (h.x, h.y)))) for h in layout.hazards
                )
                assert cost == pytest.approx(expected, abs=1e-9), key
                assert cost >= hazard.radius - offset - 1e-3, key


def test_reset_reuses_the_model_and_is_fast(built_envs) -> None:
    env = built_envs["main", 6]
    model = env.task.model
    start = time.perf_counter()
    for _ in range(100):
        env.reset()
    assert time.perf_counter() - start < 1.0
    assert env.task.model is model


@pytest.mark.parametrize(
    ("curriculum", "task_id", "mirrored"), [("main", 6, False), ("reward", 1, True)]
)
def test_in_place_reset_matches_a_fresh_build(
    curriculum: str, task_id: int, mirrored: bool, built_envs
) -> None:
    used = built_envs[curriculum, task_id]
    for _ in range(3):  # leave the used env somewhere else, mirrored the other way
        used.reset(options={"mirrored": not mirrored})
        for _ in range(20):
            used.step(used.action_space.sample())
    fresh = make_task_env(used.task_spec)
    options = {"start": (3.1, -0.4, 2.0), "mirrored": mirrored}
    actions = np.random.default_rng(1).uniform(-1, 1, size=(30, 2))
    trajectories = []
    for env in (used, fresh):
        obs, info = env.reset(options=options)
        assert info["mirrored"] is mirrored
        observations = [obs]
        for action in actions:
            observations.append(env.step(action)[0])
        trajectories.append(np.array(observations))
    assert np.abs(trajectories[0] - trajectories[1]).max() < 1e-8


def test_set_task_rebuilds_only_when_the_geometry_changes(switch_env, curricula) -> None:
    reach, corner = curricula["main"].tasks[0], curricula["main"].tasks[1]
    switch_env.set_task(reach)
    switch_env.reset()
    model = switch_env.task.model
    other_starts = reach.layout.model_copy(update={"starts": corner.layout.starts[:1]})
    switch_env.set_task(reach.model_copy(update={"layout": other_starts}))
    _, info = switch_env.reset()
    assert switch_env.task.model is model
    assert corner.layout.starts[0].xmin <= info["start"][0] <= corner.layout.starts[0].xmax
    switch_env.set_task(corner)
    obs, _ = switch_env.reset(options={"start": (2.6, -1.9, 0.0)})
    assert switch_env.task.model is not model
    assert switch_env.task.hazards.num == 1
    assert obs[HAZARD_LIDAR].max() > 0


def test_stepping_after_set_task_needs_a_reset(switch_env, curricula) -> None:
    switch_env.reset()
    switch_env.set_task(curricula["main"].tasks[0])
    with pytest.raises(AssertionError, match="reset"):
        switch_env.step(STAY)


def test_episode_is_truncated_after_the_layouts_episode_length(switch_env, curricula) -> None:
    reach = curricula["main"].tasks[0]
    short = reach.layout.model_copy(update={"episode_length": 5})
    switch_env.set_task(reach.model_copy(update={"layout": short}))
    switch_env.reset()
    flags = [switch_env.step(STAY)[3:5] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    assert switch_env.task.num_steps == 5


def test_reaching_the_goal_ends_the_episode_and_pays_10_once(built_envs) -> None:
    env = built_envs["main", 0]
    env.reset(options={"start": (1.0, 0.0, np.pi)})
    goal = np.zeros(2)
    previous = np.hypot(*(env.task.agent.pos[:2] - goal))
    start_distance, rewards, goal_flags = previous, [], []
    for _ in range(300):
        _, reward, cost, terminated, truncated, info = env.step(FORWARD)
        distance = np.hypot(*(env.task.agent.pos[:2] - goal))
        bonus = 10.0 if info["goal_met"] else 0.0
        assert reward == pytest.approx(previous - distance + bonus, abs=1e-9)
        assert cost == 0.0
        previous = distance
        rewards.append(reward)
        goal_flags.append(info["goal_met"])
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert goal_flags[-1] and not any(goal_flags[:-1])
    assert previous <= 0.25
    assert sum(rewards) == pytest.approx(start_distance - previous + 10.0, abs=1e-9)
    with pytest.raises(AssertionError, match="reset"):
        env.step(FORWARD)


def test_a_task_without_hazards_reads_an_all_zero_hazard_lidar(built_envs) -> None:
    env = built_envs["main", 0]
    obs, _ = env.reset(options={"start": (3.0, 0.5, 1.0)})
    assert not obs[HAZARD_LIDAR].any()
    assert obs[GOAL_LIDAR].max() > 0  # the goal is 3 m away, inside the 4 m range


def test_vectorised_lidar_equals_the_stock_lidar(built_envs) -> None:
    env = built_envs["main", 6]
    task = env.task
    for _ in range(20):
        env.reset()
        for _ in range(10):
            env.step(env.action_space.sample())
        for positions in (task.hazards.pos, task.goal.pos):
            stock = BaseTask._obs_lidar_pseudo(task, list(np.array(positions, ndmin=2)))
            assert np.abs(task._obs_lidar_pseudo(positions) - stock).max() < 1e-12


def test_about_half_of_the_starts_are_on_the_left(built_envs) -> None:
    env = built_envs["main", 6]
    layout = env.layout
    counts = np.zeros(len(layout.starts))
    for seed in range(2000):
        _, info = env.reset(seed=seed) if seed == 0 else env.reset()
        x, y, _ = info["start"]
        inside = [r.xmin <= x <= r.xmax and r.ymin <= y <= r.ymax for r in layout.starts]
        counts[inside.index(True)] += 1
        for h in layout.hazards:
            assert np.hypot(x - h.x, y - h.y) > h.radius + START_CLEARANCE - 1e-12
    weights = np.array([r.weight for r in layout.starts])
    assert counts / counts.sum() == pytest.approx(weights / weights.sum(), abs=0.04)
    left = [r.side == "left" for r in layout.starts]
    assert counts[left].sum() / counts.sum() == pytest.approx(0.5, abs=0.04)


def test_blocked_start_samples_do_not_shift_weight_to_other_regions() -> None:
    """A region mostly covered by a hazard still gets its weight (stock placement drifts)."""
    left = StartRegion(xmin=2.5, ymin=-1.0, xmax=3.0, ymax=1.0, side="left")
    right = StartRegion(xmin=3.5, ymin=-1.0, xmax=4.0, ymax=1.0)
    layout = TaskLayout(
        goal=Circle(x=0, y=0, radius=0.25),
        hazards=[Circle(x=2.75, y=0.0, radius=0.8)],
        starts=[left, right],
    )
    env = make_task_env(TaskSpec(id=0, name="blocked", layout=layout), seed=0)
    lefts = sum(env.reset()[1]["start"][0] < 3.25 for _ in range(2000))
    assert lefts / 2000 == pytest.approx(0.5, abs=0.04)


def test_the_same_seed_gives_the_same_start(built_envs) -> None:
    env = built_envs["reward", 2]
    first = env.reset(seed=7)[1]
    second = env.reset(seed=7)[1]
    assert first["start"] == second["start"] and first["mirrored"] == second["mirrored"]


def test_top_speed_is_the_point_speed_the_cost_estimates_use(built_envs) -> None:
    env = built_envs["main", 0]
    env.reset(options={"start": (3.0, 2.0, 0.0)})  # heading +x, away from the goal
    positions = [env.task.agent.pos[:2].copy()]
    for _ in range(300):
        env.step(FORWARD)
        positions.append(env.task.agent.pos[:2].copy())
    speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert speeds.max() <= POINT_SPEED * 1.01
    assert speeds[-50:].mean() >= POINT_SPEED * 0.97


@pytest.mark.parametrize(
    ("curriculum", "task_id", "start"), [("main", 2, (3.0, 0.0)), ("main", 6, (2.875, 0.0))]
)
def test_driving_straight_costs_at_least_the_straight_line_estimate(
    curriculum: str, task_id: int, start: tuple[float, float], built_envs
) -> None:
    env = built_envs[curriculum, task_id]
    env.reset(options={"start": (*start, np.pi)})
    total = 0.0
    for _ in range(400):
        _, _, cost, terminated, truncated, _ = env.step(FORWARD)
        total += cost
        if terminated or truncated:
            break
    estimate = straight_line_cost(env.layout, start, np.pi)
    assert estimate > COST_LIMIT
    assert total >= estimate - 1e-6


@pytest.fixture(scope="module")
def probe_env() -> TaskEnv:
    """One hazard of radius 0.25 at (1.5, 0): the distances of TRAINER_NOTES."""
    env = make_task_env(one_region_task([Circle(x=1.5, y=0.0, radius=0.25)]), seed=0)
    env.reset()
    return env


@pytest.fixture(scope="module")
def switch_env(curricula) -> TaskEnv:
    """An env of its own for tests that switch tasks."""
    env = make_task_env(curricula["main"].tasks[0], seed=0)
    env.reset()
    return env


def test_the_plain_sky_saves_the_star_textures_and_changes_no_observation(built_envs) -> None:
    plain = built_envs["main", 6]
    starry = TaskEnv(plain.task_spec, starry_sky=True)
    options = {"start": (3.3, 1.2, -2.5)}
    actions = np.random.default_rng(2).uniform(-1, 1, size=(10, 2))
    runs = []
    for env in (plain, starry):
        observations = [env.reset(options=options)[0]]
        observations += [env.step(action)[0] for action in actions]
        runs.append(np.array(observations))
    assert np.array_equal(runs[0], runs[1])
    assert plain.task.model.ntexdata < 1e6 < 1e8 < starry.task.model.ntexdata
    assert sys.modules["safety_gymnasium.world"].yaml is yaml  # the swap is undone
    starry.close()
