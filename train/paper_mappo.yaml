comment: >-
  The paper's MAPPO recipe (docs/paper.md; the paper's
  BenchMARL fork jacobljungberg/BenchMARL, conf/experiment/base_experiment.yaml,
  conf/algorithm/mappo.yaml, conf/task/customenv/info_relay.yaml), as far as relay-train's
  settings express it. Run it for the paper's 9,000,000 frames:
  relay-train --algo mappo --scenario iso --agents K --steps 9000000 --seed 0 --out RUN
  --hyperparams train/paper_mappo.yaml.
  Aids as the paper's runs: the exchange bonus and the curriculum in the first 5,000 episodes of
  each game (environment instance), each drone paid the team reward plus its own bonus
  (credit: drone).
  The entropy coefficient: 0.2, multiplied by 0.995 after every batch (entropy_decay).
  Not expressible yet (docs/probes.md, "The paper presets"): the fork's model layers (its
  conf/model file is not public; BenchMARL's default MLP 256 x 256 Tanh is used).
algo: mappo
action_type: discrete        # the fork's prefer_continuous_actions: False
observation: local
n_games: 10                  # on_policy_n_envs_per_worker: 10
hyperparams:
  frames_per_batch: 6000
  experiment:
    lr: 0.00005
    adam_eps: 0.000001
    clip_grad_norm: true
    clip_grad_val: 5.0
    on_policy_n_minibatch_iters: 15
    on_policy_minibatch_size: 400
    share_policy_params: true
  algorithm:
    share_param_critic: true
    clip_epsilon: 0.2
    entropy_coef: 0.2        # the fork: x 0.995 after every batch (about 1e-4 after 9M frames)
    entropy_decay: 0.995
    critic_coef: 1.0
    loss_critic_type: l2
    lmbda: 0.9
    scale_mapping: biased_softplus_1.0
    use_tanh_normal: true
    minibatch_advantage: false
  model:
    num_cells: [256, 256]    # BenchMARL's default MLP (the fork's model file is not public)
aids:                        # the first 5,000 episodes of each game; each drone paid the team
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: null, episodes: 5000, credit: drone}
  curriculum: {share: null, episodes: 5000, start: 0.5, end: 2.0}   # reward plus its own bonus
eval: {every: 300000, n_states: 200, seed: 31415}
checkpoint_every: 600000     # the fork's checkpoint_interval
