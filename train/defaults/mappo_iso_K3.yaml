comment: >-
  MAPPO (BenchMARL), isotropic, K = 3, from scratch: relay-train's MAPPO defaults (local view,
  centralized critic, 120 games, 6,000 frames per batch, 4 passes of minibatch 1,000, lr 3e-4,
  entropy 0.01, 128 x 128) with the training aids of docs/game.md (exchange bonus for the first third,
  curriculum over the first half; train/aids_paper.yaml), the recipe of the shipped
  models/mappo_iso_K3.pt. Probe M1 of docs/probes.md (1.2M frames, 13.2 min on the loaded
  machine): held-out success 0 % up to 360,000 frames, then 92 % at 480,000 and 98 % at 960,000
  (periodic evaluation); its best model 97.0 % and V 0.805 x the baseline's on 300 other held-out
  states, its final model 85.3 % (the last iteration's policy had slipped). The V target
  (1.650) needs more frames than 1.2M:
  relay-train --algo mappo --scenario iso --agents 3 --steps 5000000 --seed 0 --out RUN
  --hyperparams train/defaults/mappo_iso_K3.yaml. relay-train's MAPPO defaults are now the
  planner warm start (docs/probes.md, W1 to W5); this file names every setting it changes.
algo: mappo
action_type: discrete
observation: local
n_games: 120
hyperparams:
  frames_per_batch: 6000
  experiment:
    lr: 0.0003
    on_policy_n_minibatch_iters: 4
    on_policy_minibatch_size: 1000
  algorithm:
    entropy_coef: 0.01
    clip_epsilon: 0.2
  model:
    num_cells: [128, 128]
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
eval: {every: 120000, n_states: 200, seed: 31415}
