# A small curriculum with layouts for the dashboard tests (the shipped ones may change).
name: dashdemo
description: Four navigation tasks, goal on the left, starts on the right, hazards growing.
target_task: 3
tasks:
  - id: 0
    name: reach
    description: No hazard.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.3}
      hazards: []
      starts: &starts
        - {xmin: 2.5, ymin: -0.75, xmax: 3.25, ymax: 0.75, weight: 0.3, side: left}
        - {xmin: 2.5, ymin: 0.75, xmax: 3.25, ymax: 2.0, weight: 0.1, side: left}
        - {xmin: 2.5, ymin: -2.0, xmax: 3.25, ymax: -0.75, weight: 0.1, side: left}
        - {xmin: 3.25, ymin: -2.0, xmax: 4.5, ymax: 2.0, weight: 0.5, side: right}
  - id: 1
    name: corner
    description: One hazard in a corner.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.3}
      hazards:
        - {x: 1.6, y: -1.0, radius: 0.5}
      starts: *starts
  - id: 2
    name: mirrored
    description: A hazard in the way, mirrored half of the time.
    layout:
      goal: {x: 0.0, y: 0.6, radius: 0.3}
      hazards:
        - {x: 1.5, y: 0.3, radius: 0.5}
        - {x: 1.5, y: 0.8, radius: 0.5}
      starts: *starts
      mirror_probability: 0.5
  - id: 3
    name: wall
    description: A wall of overlapping hazards.
    layout:
      goal: {x: 0.0, y: 0.0, radius: 0.3}
      hazards:
        - {x: 1.5, y: -1.0, radius: 0.5}
        - {x: 1.5, y: -0.5, radius: 0.5}
        - {x: 1.5, y: 0.0, radius: 0.5}
        - {x: 1.5, y: 0.5, radius: 0.5}
        - {x: 1.5, y: 1.0, radius: 0.5}
        - {x: 0.6, y: 1.2, radius: 0.5}
      starts: *starts
