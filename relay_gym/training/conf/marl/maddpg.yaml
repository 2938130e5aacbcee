comment: "relay-train --algo maddpg defaults (BenchMARL MADDPG on the paper's MADDPG view, centralized critic on the global state and all actions)"
action_type: continuous
observation: maddpg
n_games: 60
hyperparams:
  frames_per_batch: 6000
  experiment:
    lr: 0.0003
    off_policy_n_optimizer_steps: 100
    off_policy_train_batch_size: 512
    off_policy_memory_size: 300000
  model:
    num_cells: [128, 128]
