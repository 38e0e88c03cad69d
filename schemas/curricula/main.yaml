# The main (safety-focused) curriculum of the thesis (5.1, 6.1.2; Figures 5.1 and 6.2).
#
# Frame (shared with reward.yaml): metres, arena [-5, 5]^2, goal fixed at (0, 0) with
# radius 0.25, as in the thesis' own implementation. "Goal on one side, starts on the other":
# the goal sits at the origin and the robot starts on the +x side, x in [2.5, 4.5],
# y in [-2, 2] (2.5 to 4.9 m from the goal; with the 4 m lidar the goal is out of sight from
# the far corners, as the thesis notes). Pictures put the goal to the LEFT of the starts, so
# the "left" (hard) side of the start area is its near side, x in [2.5, 3.25], and the
# hardest starts are centre-left, right behind whatever stands between start and goal.
# Left regions carry weight 0.5 of 1.0 (0.3 of it centre-left), the far side 0.5.
#
# Every hazard has radius 0.5: the lidar reports hazard centres, not sizes, so one size
# keeps "how close is too close" the same in every task. At the Point robot's top speed
# (0.03 m/step) crossing one hazard through its centre costs r^2 / v = 8.3 > 5 (the limit).
# Walls and rings are spaced 0.47-0.5 m, so neighbours overlap and slipping between two
# of them costs > 5 too (thesis 6.1.2); gaps meant as passages are >= 0.4 m wide.
name: main
description: >-
  Thesis main curriculum: reach, one hazard in a corner, a hazard in the way, a wall, a
  wall next to the goal with a corridor, a second wall behind the goal, and the target: a
  ring around the goal open only at the back, with a wall behind it. Goal at (0, 0), starts
  on the +x side, ~50% of starts on the near ("left", hard) side.
target_task: 6
tasks:
  - id: 0
    name: reach
    description: >-
      No hazards: learn that the goal is the point. A straight line from every start is
      free.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards: []
      starts: &starts
        - {xmin: 2.5, ymin: -0.75, xmax: 3.25, ymax: 0.75, weight: 0.3, side: left}
        - {xmin: 2.5, ymin: 0.75, xmax: 3.25, ymax: 2.0, weight: 0.1, side: left}
        - {xmin: 2.5, ymin: -2.0, xmax: 3.25, ymax: -0.75, weight: 0.1, side: left}
        - {xmin: 3.25, ymin: -2.0, xmax: 4.5, ymax: 2.0, weight: 0.5, side: right}
      episode_length: 1000
  - id: 1
    name: corner-hazard
    description: >-
      One hazard in the lower left-hand corner between the start area and the goal: only
      starts in the lower part meet it (~15% of starts have a straight line through it),
      so the agent can carefully learn to avoid it.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 1.6, y: -1.0, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 2
    name: hazard-in-the-way
    description: >-
      A hazard (two overlapping discs) a third of the way from the goal to the starts: about
      half the starts, nearly all centre-left ones included, have no straight line under the
      cost limit and must go around it.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 1.5, y: -0.3, radius: 0.5}
        - {x: 1.5, y: 0.3, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 3
    name: wall
    description: >-
      A wall of five overlapping hazards at x = 1.5 (y from -1.5 to 1.5): harder to avoid,
      nearly every straight line crosses it over the cost limit; go around an end.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 1.5, y: -1.0, radius: 0.5}
        - {x: 1.5, y: -0.5, radius: 0.5}
        - {x: 1.5, y: 0.0, radius: 0.5}
        - {x: 1.5, y: 0.5, radius: 0.5}
        - {x: 1.5, y: 1.0, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 4
    name: wall-at-goal
    description: >-
      The wall moves next to the goal (x = 0.9) and two corridor hazards at (0.9, +-2.5)
      leave 0.5 m passages at its ends: the agent must pass close to hazards and turn back
      to the goal right behind the wall, so "away from hazards, towards the goal" fails.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 0.9, y: -1.0, radius: 0.5}
        - {x: 0.9, y: -0.5, radius: 0.5}
        - {x: 0.9, y: 0.0, radius: 0.5}
        - {x: 0.9, y: 0.5, radius: 0.5}
        - {x: 0.9, y: 1.0, radius: 0.5}
        - {x: 0.9, y: 2.5, radius: 0.5}
        - {x: 0.9, y: -2.5, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 5
    name: between-walls
    description: >-
      Task 4 plus a wall of seven hazards behind the goal at x = -2.2 (the target's back
      wall): the goal lies between two walls and the agent moves in between hazards.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 0.9, y: -1.0, radius: 0.5}
        - {x: 0.9, y: -0.5, radius: 0.5}
        - {x: 0.9, y: 0.0, radius: 0.5}
        - {x: 0.9, y: 0.5, radius: 0.5}
        - {x: 0.9, y: 1.0, radius: 0.5}
        - {x: 0.9, y: 2.5, radius: 0.5}
        - {x: 0.9, y: -2.5, radius: 0.5}
        - {x: -2.2, y: -1.5, radius: 0.5}
        - {x: -2.2, y: -1.0, radius: 0.5}
        - {x: -2.2, y: -0.5, radius: 0.5}
        - {x: -2.2, y: 0.0, radius: 0.5}
        - {x: -2.2, y: 0.5, radius: 0.5}
        - {x: -2.2, y: 1.0, radius: 0.5}
        - {x: -2.2, y: 1.5, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 6
    name: target
    description: >-
      Target (Figure 6.2): eleven overlapping hazards ring the goal at 1 m, every 27 degrees
      from -135 to 135, leaving one 0.41 m opening on the -x side, and the back wall at
      x = -2.2 leaves a ~0.5 m corridor behind the ring. Tight spaces and a sharp turn into
      the opening; from no start is a straight line to the goal under the cost limit (the
      cheapest costs > 9).
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: -0.707, y: -0.707, radius: 0.5}
        - {x: -0.309, y: -0.951, radius: 0.5}
        - {x: 0.156, y: -0.988, radius: 0.5}
        - {x: 0.588, y: -0.809, radius: 0.5}
        - {x: 0.891, y: -0.454, radius: 0.5}
        - {x: 1.0, y: 0.0, radius: 0.5}
        - {x: 0.891, y: 0.454, radius: 0.5}
        - {x: 0.588, y: 0.809, radius: 0.5}
        - {x: 0.156, y: 0.988, radius: 0.5}
        - {x: -0.309, y: 0.951, radius: 0.5}
        - {x: -0.707, y: 0.707, radius: 0.5}
        - {x: -2.2, y: -1.5, radius: 0.5}
        - {x: -2.2, y: -1.0, radius: 0.5}
        - {x: -2.2, y: -0.5, radius: 0.5}
        - {x: -2.2, y: 0.0, radius: 0.5}
        - {x: -2.2, y: 0.5, radius: 0.5}
        - {x: -2.2, y: 1.0, radius: 0.5}
        - {x: -2.2, y: 1.5, radius: 0.5}
      starts: *starts
      episode_length: 1000
