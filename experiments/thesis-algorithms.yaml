# Thesis 6.3.1 (Figure 6.5): which safe RL algorithms work with a curriculum. Target task
# 4, 1000 epochs, 15 seeds; PPO and CPO as baselines only (PPO gives the reference lines).
name: thesis-algorithms
description: >-
  Figure 6.5: CRPO, CUP, FOCOPS, PCPO, PPOEarlyTerminated, PPOLag with and without the
  static curriculum on target task 4; PPO and CPO baselines for reference.
curriculum: main
targets:
  - {task: 4, epochs: 1000}
algorithms: [OnCRPO, CUP, FOCOPS, PCPO, PPOEarlyTerminated, PPOLag]
reference_algorithms: [PPO, CPO]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: static
    policy: {kind: static}
seeds: 15
eval_every: 10
eval_episodes: 5
max_restarts: 5
