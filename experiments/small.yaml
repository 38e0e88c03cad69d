# What a 2-core machine affords in about an hour: baseline vs static vs adaptive, PPOLag,
# target task 3 (a wall of hazards between start and goal), 3 seeds x 100 epochs.
#
# Measured here: a 1000-step PPOLag epoch takes ~2-3 s on one core with two workers busy,
# an evaluation of 5 deterministic episodes ~7 s, a worker start ~10 s. 9 runs on 2 workers
# = 5 runs back to back on the busier one: 5 x (10 + 100 x 2.3 + 10 x 7) s ~ 26 min, more
# when other jobs share the cores.
#
# Scaling to 100 epochs (the thesis' headline setting is 500 epochs on task 4, SPEC 10):
# - static: the thesis schedule 10, 20, 40, 100, 300, 700 times 0.5 = 5, 10, 20 (cut at the
#   target): the run reaches its target after 20% of its budget, as the thesis' static
#   curriculum reaches task 4 at epoch 100 of 500.
# - adaptive: beta = 1.0 (the thesis' choice) and kappa = 5, the grid's smallest value;
#   the thesis' kappa = 20 needs at least 3 x 20 = 60 of the 100 epochs before the target.
name: small
description: >-
  PPOLag on target task 3 of the main curriculum, 100 epochs, 3 seeds: baseline (task 3
  only) vs static schedule (switches at 5, 10, 20 = the thesis' 10, 20, 40 scaled by 0.5)
  vs adaptive (beta 1.0, kappa 5). Evaluation every 10 epochs, 5 episodes.
curriculum: main
targets:
  - {task: 3, epochs: 100}
algorithms: [PPOLag]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: static
    policy: {kind: static}
    switch_scale: 0.5
  - name: adaptive
    policy: {kind: adaptive, beta: 1.0, kappa: 5}
seeds: 3
eval_every: 10
eval_episodes: 5
parallel: 2
max_restarts: 3
