comment: >-
  The paper's MADDPG recipe (docs/paper.md; the paper's
  BenchMARL fork jacobljungberg/BenchMARL, conf/experiment/base_experiment.yaml,
  conf/task/customenv/info_relay.yaml; BenchMARL's MADDPG config), as far as relay-train's
  settings express it. Run it for the paper's 9,000,000 frames:
  relay-train --algo maddpg --scenario iso --agents K --steps 9000000 --seed 0 --out RUN
  --hyperparams train/paper_maddpg.yaml.
  Exploration noise: 0.8 annealed to 0.01 over exploration_anneal_frames (null: BenchMARL's
  max_n_frames / 3, the first third of the run, as the paper). Aids as the paper's runs: the
  exchange bonus and the curriculum in the first 5,000 episodes of each game (environment
  instance), each drone paid the team reward plus its own bonus (credit: drone).
  Not expressible yet (docs/probes.md, "The paper presets"): the fork's model layers (its
  conf/model file is not public; BenchMARL's default MLP 256 x 256 Tanh is used).
algo: maddpg
action_type: continuous
observation: maddpg          # the paper's MADDPG view
n_games: 10                  # off_policy_n_envs_per_worker: 10
hyperparams:
  frames_per_batch: 6000
  experiment:
    lr: 0.00005
    adam_eps: 0.000001
    clip_grad_norm: true
    clip_grad_val: 5.0
    off_policy_n_optimizer_steps: 1000
    off_policy_train_batch_size: 128
    off_policy_memory_size: 1000000
    off_policy_init_random_frames: 0
    soft_target_update: true
    polyak_tau: 0.005
    exploration_eps_init: 0.8
    exploration_eps_end: 0.01
    exploration_anneal_frames: null
    share_policy_params: true
  algorithm:
    share_param_critic: true
    loss_function: l2
    delay_value: true
    use_tanh_mapping: true
  model:
    num_cells: [256, 256]    # BenchMARL's default MLP (the fork's model file is not public)
aids:                        # the first 5,000 episodes of each game; each drone paid the team
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: null, episodes: 5000, credit: drone}
  curriculum: {share: null, episodes: 5000, start: 0.5, end: 2.0}   # reward plus its own bonus
eval: {every: 300000, n_states: 200, seed: 31415}
checkpoint_every: 600000
