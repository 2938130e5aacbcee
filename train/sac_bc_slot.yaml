comment: >-
  SAC, one policy shared by the drones (slot view, local observations), warm-started from the
  planner: the actor regressed onto its actions, both Q heads onto its returns (targets copied),
  then SAC with a small fixed entropy coefficient and learning rate, so that its exploration does
  not wash the warm start out. 64 x 64 networks keep the model file under 1 MB.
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
  gradient_steps: 1
  buffer_size: 300000
  learning_rate: 0.0001
  ent_coef: 0.001
  gamma: 0.99
  policy_kwargs:
    net_arch: [64, 64]
warm_start: {expert: planner, n_states: 4000, epochs: 10, batch_size: 4096, learning_rate: 0.001}
aids: {bonus: null, curriculum: null}
eval: {every: 25000, n_states: 200, seed: 31415}
checkpoint_every: 25000
