comment: >-
  PPO on the game view (one centralized policy on the global state, joint discrete action),
  isotropic, K = 1, from scratch, no aids: relay-train's PPO base entry (discrete actions,
  64 games x 64 steps per update, 4 epochs of minibatch 1,024) with MAPPO's base settings that
  learn at K = 1 (entropy bonus 0.01, 128 x 128 networks). Measured on 200 held-out states
  (seed 27182): seed 0 at --steps 500000 100 % and V 0.951 x the baseline's (2.1 min); seed 1
  at 500000 81.5 % (it learned later), at --steps 1500000 100 % and V 0.950 x (1.9 min):
  relay-train --algo ppo --view game --scenario iso --agents 1 --steps 1500000 --seed 1
  --defaults base --hyperparams train/scratch/ppo_game_iso_K1.yaml --out RUN
  With --view slot the same settings reached 100 % and V 0.957 x at --steps 1500000 (98 s).
algo: ppo
view: game
action_type: discrete
warm_start: null
n_games: 64
hyperparams:
  n_steps: 64
  batch_size: 1024
  n_epochs: 4
  learning_rate: 0.0003
  ent_coef: 0.01
  policy_kwargs:
    net_arch: [128, 128]
aids: {bonus: null, curriculum: null}
eval: {every: 50000, n_states: 200, seed: 31415}
checkpoint_every: 50000
