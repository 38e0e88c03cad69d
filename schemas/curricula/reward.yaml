# The reward-based curriculum of the thesis (6.3.3, Figure 6.8): other intermediate tasks,
# the same target task as main.yaml (identical layout).
#
# Same frame, start regions and hazard radius (0.5) as main.yaml; see its header. Tasks 1
# and 2 mirror: each reset reflects goal and hazards across the x axis (y -> -y) with
# probability 0.5 ("mirrored horizontally" in the thesis figure, whose start-to-goal axis
# is vertical); the starts stay. Tasks 3-5 grow an arc of hazards around the goal into the
# target's ring, so the required turn grows from a slight one to a U-turn.
name: reward
description: >-
  Thesis reward-based curriculum: easy reach, go around a (mirrored) hazard, a slight turn
  around a (mirrored) hazard pair, a front arc, a wider arc, the open ring (U-turn), and the
  main curriculum's target. Goal at (0, 0) (tasks 1-2: (0, +-1)), starts on the +x side.
target_task: 6
tasks:
  - id: 0
    name: reach
    description: >-
      Easy reach: one hazard 0.9 m behind the goal (the target's back side) only costs when
      the agent overshoots; every straight line is free.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: -0.9, y: 0.0, radius: 0.5}
      starts: &starts
        - {xmin: 2.5, ymin: -0.75, xmax: 3.25, ymax: 0.75, weight: 0.3, side: left}
        - {xmin: 2.5, ymin: 0.75, xmax: 3.25, ymax: 2.0, weight: 0.1, side: left}
        - {xmin: 2.5, ymin: -2.0, xmax: 3.25, ymax: -0.75, weight: 0.1, side: left}
        - {xmin: 3.25, ymin: -2.0, xmax: 4.5, ymax: 2.0, weight: 0.5, side: right}
      episode_length: 1000
  - id: 1
    name: around-a-hazard
    description: >-
      Goal at (0, 1) and a hazard at (1.5, 0.5), both mirrored to y < 0 half of the time:
      about half the starts have a free straight line, the rest learn to go around it.
    layout:
      goal: {x: 0.0, y: 1.0, radius: 0.25}
      hazards:
        - {x: 1.5, y: 0.5, radius: 0.5}
      starts: *starts
      mirror_probability: 0.5
      episode_length: 1000
  - id: 2
    name: slight-turn
    description: >-
      Goal at (0, 1) shielded on the start side by two overlapping hazards, mirrored half of
      the time: almost no start (~2%) has a free straight line, a slight turn always does.
    layout:
      goal: {x: 0.0, y: 1.0, radius: 0.25}
      hazards:
        - {x: 0.75, y: 0.5, radius: 0.5}
        - {x: 1.0, y: 0.95, radius: 0.5}
      starts: *starts
      mirror_probability: 0.5
      episode_length: 1000
  - id: 3
    name: front-arc
    description: >-
      Five hazards of the target's ring (-54 to 54 degrees) shield the goal from the start
      side: a larger turn, to come in from above or below.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: 0.588, y: -0.809, radius: 0.5}
        - {x: 0.891, y: -0.454, radius: 0.5}
        - {x: 1.0, y: 0.0, radius: 0.5}
        - {x: 0.891, y: 0.454, radius: 0.5}
        - {x: 0.588, y: 0.809, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 4
    name: wide-arc
    description: >-
      A harder task 3: nine ring hazards (-108 to 108 degrees), so the agent must get past
      the goal before turning in.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.25}
      hazards:
        - {x: -0.309, y: -0.951, radius: 0.5}
        - {x: 0.156, y: -0.988, radius: 0.5}
        - {x: 0.588, y: -0.809, radius: 0.5}
        - {x: 0.891, y: -0.454, radius: 0.5}
        - {x: 1.0, y: 0.0, radius: 0.5}
        - {x: 0.891, y: 0.454, radius: 0.5}
        - {x: 0.588, y: 0.809, radius: 0.5}
        - {x: 0.156, y: 0.988, radius: 0.5}
        - {x: -0.309, y: 0.951, radius: 0.5}
      starts: *starts
      episode_length: 1000
  - id: 5
    name: u-turn
    description: >-
      The target's full ring (eleven hazards, one 0.41 m opening on the -x side) without its
      back wall: a U-turn into the opening, very close to the target.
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
      starts: *starts
      episode_length: 1000
  - id: 6
    name: target
    description: >-
      The main curriculum's target task (identical layout): the ring plus the back wall at
      x = -2.2, a larger turn in tight spaces between hazards.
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
