# A tiny grid to try relay-sweep and its report in a few minutes (the numbers mean nothing:
# 5,000 game steps of PPO learn little). docs/sweep.md shows its report.
#   relay-sweep train/grids/demo_tiny.yaml
#   relay-sweep report runs/sweep_demo
description: PPO, iso, K = 1 and 2, 3 seeds, 5,000 game steps, 200 evaluation states.
cost: about 6 x 40 s of CPU (one cell is a relay-train and a relay-eval start, mostly imports).
out: runs/sweep_demo
algorithms: [ppo]
scenarios: [iso]
agents: [1, 2]
seeds: [0, 1, 2]
steps: 5000
set:
  ppo: [n_games=8, hyperparams.batch_size=256, eval.every=1000, eval.n_states=50,
        checkpoint_every=1000]
eval:
  n_states: 200
  seed: 20250101
