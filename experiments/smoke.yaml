# The smallest end-to-end experiment: what the tests run (two 3-epoch runs, ~30 s).
name: smoke
description: >-
  Plumbing check: PPOLag baseline vs a static curriculum that moves from task 0 to the
  target task 1 at epoch 2; one seed, three epochs, one evaluation at the end.
curriculum: main
targets:
  - {task: 1, epochs: 3}
algorithms: [PPOLag]
variants:
  - name: baseline
    policy: {kind: baseline}
  - name: static
    policy: {kind: static, switch_epochs: [2]}
seeds: [0]
eval_every: 3
eval_episodes: 2
parallel: 2
max_restarts: 2
