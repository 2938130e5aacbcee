# The grid of the tutorial "A scaling study in five commands" (docs/tutorials/scaling-study.md):
# PPO on the slot view, the learner alone (no warm start), iso, K = 1, 3, 5, three seeds.
# 5,000 game steps per cell learn little: the grid shows the mechanics in minutes.
description: PPO (slot view, from scratch), iso, K = 1, 3, 5, seeds 0, 1, 2, 5,000 game steps, 200 evaluation states.
cost: 9 cells of about 40 s of CPU each (one relay-train and one relay-eval start, mostly imports).
out: runs/scaling_tiny
algorithms: [ppo]
scenarios: [iso]
agents: [1, 3, 5]
seeds: [0, 1, 2]
steps: 5000
set:
  ppo: [n_games=8, hyperparams.batch_size=256, eval.every=1000, eval.n_states=50,
        checkpoint_every=1000, action_type=discrete]
eval:
  n_states: 200
  seed: 20250101
