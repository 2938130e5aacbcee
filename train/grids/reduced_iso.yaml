# The reduced scaling study of issue 20: isotropic, jammer-free, K = 1, 3, 5, 3 seeds, for MAPPO,
# PPO on the slot view and the best off-policy learner of the shipped models (MADDPG: V 0.56,
# 0.29 at K = 1, 3 against SAC warm-started from the planner's 0.00, -0.34; models/models.csv).
# 27 cells, each evaluated with the baseline on the paper's 10,000 fixed states per K.
#   relay-sweep train/grids/reduced_iso.yaml            # local, 2 cells at a time on 2 cores
#   relay-sweep report runs/reduced_iso
description: >-
  MAPPO with the paper's aids (train/aids_paper.yaml) for 1,500,000 frames (the shipped K = 3
  iso-jam/dir models' length); PPO on the slot view warm-started from the planner
  (train/ppo_bc_slot.yaml, --warm-start planner; the best shipped PPO, ppo_pl_iso_K*) for
  300,000 game steps; MADDPG with the aids for 500,000 frames (the shipped maddpg_iso_K3/K5).
cost: >-
  Measured (docs/sweep.md): 75 minutes of wall clock for the 27 cells with 2 at a time on a
  shared 2-core machine, 2.5 hours of commands: training MAPPO 3.7 to 9.2 min, MADDPG 5.0 to
  7.7 min, PPO 1.0 to 3.6 min per run (K = 1 to 5), plus 19 to 47 s of evaluation per cell.
out: runs/reduced_iso
# defaults: base: the cells ran before relay-train's defaults table had tuned entries for these
# algorithms; with the tuned ones they would train otherwise. ppo_slot is warm-started from the
# planner (warm_start: relay-train's --warm-start; the same settings as the set:
# [warm_start.expert=planner] the cells ran with).
algorithms:
  - {algo: mappo, defaults: base}
  - name: ppo_slot
    algo: ppo
    view: slot
    hyperparams: ../ppo_bc_slot.yaml
    warm_start: planner
    defaults: base
  - {algo: maddpg, defaults: base}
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
