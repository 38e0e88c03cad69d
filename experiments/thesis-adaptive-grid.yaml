# Thesis 6.4.1 (Figure 6.12, B.15): tuning the adaptive curriculum. PPOLag on the full
# curriculum (target task 6), 3000 epochs, beta in {0.5, 1.0, 1.5} x kappa in {5, 10, 20},
# 10 seeds. Strict settings (beta 0.5) often never reach the target: the task-progression
# figure shows it. The baseline is included so the report has something to compare to.
name: thesis-adaptive-grid
description: >-
  Adaptive beta/kappa grid: PPOLag, target task 6, 3000 epochs, 9 combinations, 10 seeds.
curriculum: main
targets:
  - {task: 6, epochs: 3000}
algorithms: [PPOLag]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: adaptive
    policy: {kind: adaptive}
    grid: {beta: [0.5, 1.0, 1.5], kappa: [5, 10, 20]}
seeds: 10
eval_every: 10
eval_episodes: 5
max_restarts: 5
