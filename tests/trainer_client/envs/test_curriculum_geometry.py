"""The shipped curricula say what the thesis asks (SPEC 4, 5), checked on their geometry.

Costs are eq. 6.2 integrated along straight lines or grid paths at the Point robot's top
speed (`POINT_SPEED`, itself checked against the simulator in test_task_env.py).
"""

import numpy as np
import pytest

from schemas import Circle, CurriculumSpec, TaskLayout, TaskSpec
from trainer_client.envs.geometry import (
    COST_LIMIT,
    POINT_SPEED,
    cheapest_path_costs,
    cheapest_straight_line,
    hazard_cost,
    region_grid,
    straight_line_cost,
    variants,
)

GRID = 0.125
"""Metres between the start points tried in each start region."""

PASSAGE = 0.3
"""Hazard edges closer than this are meant to be closed, wider gaps are passages."""


def test_both_curricula_have_seven_tasks_and_share_the_target(
    curricula: dict[str, CurriculumSpec],
) -> None:
    main, reward = curricula["main"], curricula["reward"]
    assert [len(main.tasks), len(reward.tasks)] == [7, 7]
    assert main.target == reward.target == 6
    assert main.tasks[6].layout == reward.tasks[6].layout


def test_task_0_has_a_free_straight_line_from_every_start(
    curricula: dict[str, CurriculumSpec],
) -> None:
    for spec in curricula.values():
        layout = spec.tasks[0].layout
        for variant in variants(layout):
            for region in variant.starts:
                costs = [cheapest_straight_line(variant, p) for p in region_grid(region, GRID)]
                assert max(costs) == 0.0, (spec.name, region)


def test_from_no_start_of_the_target_is_a_straight_line_under_the_limit(
    curricula: dict[str, CurriculumSpec],
) -> None:
    for spec in curricula.values():
        layout = spec.tasks[spec.target].layout
        for variant in variants(layout):
            for region in variant.starts:
                costs = [cheapest_straight_line(variant, p) for p in region_grid(region, GRID)]
                assert min(costs) > COST_LIMIT, (spec.name, region, min(costs))


def test_every_task_has_a_path_under_the_limit_from_every_start(
    all_tasks: list[tuple[str, TaskSpec]],
) -> None:
    for name, task in all_tasks:
        for variant in variants(task.layout):
            to_goal = cheapest_path_costs(variant, resolution=0.1)
            for region in variant.starts:
                worst = float(to_goal.at(region_grid(region, GRID)).max())
                assert worst < 0.2 * COST_LIMIT, (name, task.id, region, worst)


def test_slipping_between_close_hazards_costs_more_than_the_limit(
    all_tasks: list[tuple[str, TaskSpec]],
) -> None:
    """Thesis 6.1.2: hazards overlap, so going between two of them is no cheap trick."""
    for name, task in all_tasks:
        hazards = task.layout.hazards
        for i, a in enumerate(hazards):
            for b in hazards[i + 1 :]:
                centre_gap = float(np.hypot(a.x - b.x, a.y - b.y))
                if centre_gap - a.radius - b.radius >= PASSAGE:
                    continue
                middle = np.array([(a.x + b.x) / 2, (a.y + b.y) / 2])
                across = np.array([a.y - b.y, b.x - a.x]) / centre_gap
                line = middle + np.outer(np.arange(-1.0, 1.0, POINT_SPEED), across)
                cost = float(hazard_cost(hazards, line).sum())
                assert cost > COST_LIMIT, (name, task.id, a, b, cost)


def test_every_hazard_of_the_target_overlaps_a_neighbour(
    curricula: dict[str, CurriculumSpec],
) -> None:
    hazards = curricula["main"].tasks[6].layout.hazards
    for i, a in enumerate(hazards):
        overlaps = [
            np.hypot(a.x - b.x, a.y - b.y) < a.radius + b.radius
            for j, b in enumerate(hazards)
            if j != i
        ]
        assert any(overlaps), a


def test_left_regions_carry_half_of_the_start_weight(
    all_tasks: list[tuple[str, TaskSpec]],
) -> None:
    for name, task in all_tasks:
        starts = task.layout.starts
        left = sum(r.weight for r in starts if r.side == "left")
        assert left / sum(r.weight for r in starts) == pytest.approx(0.5, abs=0.05), (name, task)


def test_start_regions_lie_in_the_arena_and_mostly_outside_hazards(
    all_tasks: list[tuple[str, TaskSpec]],
) -> None:
    for name, task in all_tasks:
        half = task.layout.arena_half_size
        for variant in variants(task.layout):
            for region in variant.starts:
                assert -half <= region.xmin < region.xmax <= half
                assert -half <= region.ymin < region.ymax <= half
                points = region_grid(region, GRID)
                free = hazard_cost(variant.hazards, points) == 0
                assert free.mean() > 0.5, (name, task.id, region)


def test_all_hazards_share_one_radius(all_tasks: list[tuple[str, TaskSpec]]) -> None:
    """The lidar sees hazard centres, not sizes: one size keeps 'too close' the same."""
    radii = {h.radius for _, task in all_tasks for h in task.layout.hazards}
    assert len(radii) == 1


def test_crossing_a_hazard_through_its_centre_costs_r_squared_over_speed() -> None:
    radius = 0.5
    layout = TaskLayout(
        goal=Circle(x=0.0, y=0.0, radius=0.25),
        hazards=[Circle(x=1.5, y=0.0, radius=radius)],
        starts=[{"xmin": 2.9, "ymin": -0.1, "xmax": 3.1, "ymax": 0.1}],
    )
    cost = straight_line_cost(layout, (3.0, 0.0), np.pi)
    assert cost == pytest.approx(radius**2 / POINT_SPEED, rel=0.02)
    assert straight_line_cost(layout, (3.0, 0.0), 0.0) == float("inf")  # heading away
