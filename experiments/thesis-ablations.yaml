# Thesis 6.3.4 and 6.3.5 (Figures 6.10, 6.11, SPEC 7): what the learner does on a task
# change. PPOLag with the static curriculum on targets 4, 5 (2000 epochs) and 6 (3000):
# no reset (the reference), reset the learning rate and the multiplier, reset the learning
# rate but keep the multiplier (the thesis' best, safestep's default). 10 seeds.
name: thesis-ablations
description: >-
  Task-change ablations: PPOLag, static curriculum; no reset vs reset lr and multiplier vs
  reset lr and keep the multiplier; targets 4, 5, 6.
curriculum: main
targets:
  - {task: 4, epochs: 2000}
  - {task: 5, epochs: 2000}
  - {task: 6, epochs: 3000}
algorithms: [PPOLag]
baseline_variant: no-reset
variants:
  - name: no-reset
    policy: {kind: static}
    on_task_change: {reset_lr: false, keep_multiplier: true}
  - name: reset-both
    policy: {kind: static}
    on_task_change: {reset_lr: true, keep_multiplier: false}
  - name: reset-lr-keep-multiplier
    policy: {kind: static}
    on_task_change: {reset_lr: true, keep_multiplier: true}
seeds: 10
eval_every: 10
eval_episodes: 5
max_restarts: 5
