# One cell of docs/tutorials/scaling_tiny.yaml with a smaller budget: what the docs test runs in
# place of the tutorial's grid (the same commands, seconds instead of minutes).
description: PPO (slot view, from scratch), iso, K = 1, seeds 0 and 1, 600 game steps, 10 evaluation states.
out: runs/scaling_smoke
algorithms: [ppo]
scenarios: [iso]
agents: [1]
seeds: [0, 1]
steps: 600
set:
  ppo: [n_games=8, hyperparams.batch_size=64, hyperparams.n_steps=16, eval.every=300,
        eval.n_states=8, checkpoint_every=300, action_type=discrete]
eval:
  n_states: 10
  seed: 20250101
