comment: "relay-train --algo mappo defaults (BenchMARL MAPPO: shared actor on the local view, centralized critic on the global state)"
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
  model:
    num_cells: [128, 128]
