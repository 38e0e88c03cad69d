# The thesis' headline setting (SPEC 10, Table 6.2): PPOLag, target task 4, 500 epochs,
# 10 seeds; baseline vs the static schedule (3 -> 4 at epoch 100) vs the adaptive
# curriculum (beta 1.0, kappa 20; the thesis' one reached task 4 around epoch 350).
# 30 runs x 500 epochs: for a cluster (`safestep experiment plan ... --slurm`).
name: thesis-task4
description: >-
  Table 6.2: PPOLag on target task 4, 500 epochs, 10 seeds: baseline vs static
  (10, 20, 40, 100) vs adaptive (beta 1.0, kappa 20).
curriculum: main
targets:
  - {task: 4, epochs: 500}
algorithms: [PPOLag]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: static
    policy: {kind: static, switch_epochs: [10, 20, 40, 100, 300, 700]}
  - name: adaptive
    policy: {kind: adaptive, beta: 1.0, kappa: 20}
seeds: 10
eval_every: 10
eval_episodes: 5
parallel: 2
max_restarts: 5
