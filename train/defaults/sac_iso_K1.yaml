comment: >-
  SAC, slot view, isotropic, K = 1, from scratch (issue 17; docs/probes.md, probes S1-S4). A fixed
  entropy coefficient of 0.005 instead of "auto" (whose alpha starts at 1: the entropy bonus of
  every step outweighs motion costs of about 0.01 a step, so not delivering pays), 8 gradient
  steps per vector step of 16 transitions instead of 1, and 64 x 64 networks instead of SB3's
  256 x 256 (an 8-fold update budget at about the same cost per step). No aids. Measured: 100 %
  success, V 0.883 against the baseline's 0.886 on 300 held-out states after 30,000 game steps
  (5.1 min on the shared 2-core machine):
  relay-train --algo sac --scenario iso --agents 1 --steps 30000 --seed 0 --out RUN
  --hyperparams train/defaults/sac_iso_K1.yaml
algo: sac
view: slot
critic: local
action_type: continuous
observation: local
n_games: 16
hyperparams:
  learning_starts: 1000
  batch_size: 256
  train_freq: 1
  gradient_steps: 8
  buffer_size: 300000
  ent_coef: 0.005
  policy_kwargs:
    net_arch: [64, 64]
aids: {bonus: null, curriculum: null}
eval: {every: 10000, n_states: 200, seed: 31415}
checkpoint_every: 10000
