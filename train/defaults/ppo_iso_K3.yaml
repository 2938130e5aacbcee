comment: >-
  PPO, slot view, isotropic, K = 3, from scratch: the configuration of the README's K = 3 run 4
  (train/ppo_slot_iso_K3_big.yaml, "### K = 3: PPO on the slot view, with and without the aids"):
  the training aids of docs/game.md (exchange bonus for the first third, curriculum over the first
  half), learning rate falling linearly from 3e-4 to 0, no entropy bonus, 128 x 128 networks;
  its README row is over 10M game steps. Without the aids the same configuration stands still
  (README run 5), as relay-train's plain PPO defaults did in issue 17. The aids' schedules are
  shares of --steps, so the run length matters. In docs/probes.md, P1-P3 (1M and 5M step
  schedules, stopped at about 300,000 game steps) had not learned by then,
  and P5 (--steps 1500000, 9.5 min) ended standing still (0 % success, V 0 on 300 held-out
  states). Run it as the README did:
  relay-train --algo ppo --scenario iso --agents 3 --steps 10000000 --seed 0 --out RUN
  --hyperparams train/defaults/ppo_iso_K3.yaml
algo: ppo
view: slot
critic: local
action_type: discrete
observation: local
n_games: 64
hyperparams:
  n_steps: 64
  batch_size: 2048
  n_epochs: 5
  learning_rate: lin_3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [128, 128]
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
eval: {every: 100000, n_states: 200, seed: 31415}
checkpoint_every: 100000
