comment: >-
  PPO, one policy shared by the drones (slot view, local observations, continuous actions),
  warm-started by imitating the baseline's training episodes (relay_gym.training.imitation),
  then fine-tuned with a small learning rate and clip range so that RL refines the imitation
  instead of forgetting it. No exchange bonus or curriculum: the warm start already delivers.
algo: ppo
view: slot
critic: local
action_type: continuous
observation: local
n_games: 64
hyperparams:
  n_steps: 64            # per slot: 64 x 64 games x K slots per update
  batch_size: 2048
  n_epochs: 4
  learning_rate: 0.00005
  gamma: 0.99            # the game's gamma (V's discount)
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [128, 128]
# the expert: --warm-start baseline (the ppo_bc models) or --warm-start planner (the ppo_pl ones)
warm_start: {n_states: 4000, epochs: 10, batch_size: 4096, learning_rate: 0.001, log_std: -1.0}
aids: {bonus: null, curriculum: null}
eval: {every: 50000, n_states: 200, seed: 31415}
checkpoint_every: 50000
