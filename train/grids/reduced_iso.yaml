# The reduced scaling study of issue 20: isotropic, jammer-free, K = 1, 3, 5, 3 seeds, for MAPPO,
# PPO on the slot view and the best off-policy learner of the shipped models (MADDPG: V 0.56,
# 0.29 at K = 1, 3 against SAC warm-started from the planner's 0.00, -0.34; models/models.csv).
# 27 cells, each evaluated with the baseline on the paper's 10,000 fixed states per K.
#   relay-sweep train/grids/reduced_iso.yaml            # local, 2 cells at a time on 2 cores
#   relay-sweep report runs/reduced_iso
description: >-
  MAPPO with the paper's aids (train/aids_paper.yaml) for 1,500,000 frames (the shipped K = 3
  iso-jam/dir models' length); PPO on the slot view warm-started from the planner
  (train/ppo_bc_slot.yaml, warm_start.expert=planner; the best shipped PPO, ppo_pl_iso_K*) for
  300,000 game steps; MADDPG with the aids for 500,000 frames (the shipped maddpg_iso_K3/K5).
cost: >-
  From models/models.csv's training minutes on the 2-core machine: MAPPO 1.5M about 4 to 5 min,
  PPO 300k about 0.5 to 3 min, MADDPG 500k about 3 to 4 min per run, plus about 1 to 2 min of
  evaluation per cell: about 15 minutes of wall clock per (K, seed) for the three algorithms,
  2 to 3 hours for the 27 cells with 1 to 2 cells at a time on 2 idle cores (more when the
  machine is shared).
out: runs/reduced_iso
algorithms:
  - mappo
  - name: ppo_slot
    algo: ppo
    view: slot
    hyperparams: ../ppo_bc_slot.yaml
    set: [warm_start.expert=planner]
  - maddpg
scenarios: [iso]
agents: [1, 3, 5]
seeds: [0, 1, 2]
steps:
  mappo: 1500000
  ppo_slot: 300000
  maddpg: 500000
hyperparams:
  mappo: ../aids_paper.yaml
  maddpg: ../aids_paper.yaml
eval:
  n_states: 10000
  seed: 20250101
