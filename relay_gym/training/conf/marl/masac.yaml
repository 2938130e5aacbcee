comment: "relay-train --algo masac defaults (BenchMARL MASAC on the local view, centralized critics on the global state)"
action_type: continuous
observation: local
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
