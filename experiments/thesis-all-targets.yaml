# Thesis 6.3.2 and 6.4.2 (Figures 6.6, 6.7, 6.13): every task but 0 as the target, trained
# 500 epochs (tasks 1, 2), 2000 (tasks 3-5) or 3000 (the target task 6); the four
# algorithms that work with a curriculum, each as baseline, static and adaptive; PPO and
# CPO baselines for reference. 10 seeds: 6 x (4 x 3 + 2) x 10 = 840 runs, for a cluster.
name: thesis-all-targets
description: >-
  All tasks as targets: CUP, FOCOPS, PPOLag, PPOEarlyTerminated x baseline / static /
  adaptive (beta 1.0, kappa 20), PPO and CPO baselines, 10 seeds.
curriculum: main
targets:
  - {task: 1, epochs: 500}
  - {task: 2, epochs: 500}
  - {task: 3, epochs: 2000}
  - {task: 4, epochs: 2000}
  - {task: 5, epochs: 2000}
  - {task: 6, epochs: 3000}
algorithms: [CUP, FOCOPS, PPOLag, PPOEarlyTerminated]
reference_algorithms: [PPO, CPO]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: static
    policy: {kind: static}
  - name: adaptive
    policy: {kind: adaptive, beta: 1.0, kappa: 20}
seeds: 10
eval_every: 10
eval_episodes: 5
max_restarts: 5
