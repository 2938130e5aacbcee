comment: >-
  PPO, one policy shared by the drones (slot view, local observations, discrete actions) with
  the training aids of docs/game.md: exchange bonus for the first third of training, curriculum
  widening over the first half. The second K = 3 run of the README: the same with the learning rate falling to 0.
algo: ppo
view: slot
critic: local
action_type: discrete
observation: local
n_games: 64
hyperparams:
  n_steps: 64            # per slot: 64 x 64 games x K slots per update
  batch_size: 2048
  n_epochs: 5
  learning_rate: lin_3e-4   # falls linearly to 0 over --steps
  gamma: 0.99            # the game's gamma (V's discount)
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.005
  policy_kwargs:
    net_arch: [64, 64]
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
eval: {every: 100000, n_states: 200, seed: 31415}
checkpoint_every: 100000
