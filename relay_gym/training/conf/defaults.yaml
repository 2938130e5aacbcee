# relay-train's defaults table: per algorithm, then scenario, then K (format: the docstring of
# relay_gym/training/frameworks.py). Merged over the settings' own defaults and under
# --hyperparams and --set; config.yaml's sources say which entries a run used.
#
#   ALGO:
#     base: {settings}              every scenario and K
#     scenarios:
#       SCENARIO | "*":             iso, iso-jam, dir, dir-jam, or any
#         K | "A-B" | "A+" | "*": {settings}
#
# The base entries are the per-algorithm defaults of the first training round; tuned (algorithm, scenario, K) entries go under "scenarios".

ppo:
  base:
    action_type: discrete
    hyperparams:
      n_steps: 64
      n_epochs: 4
      batch_size: 1024
      policy_kwargs: {net_arch: [64, 64]}
  scenarios:
    # tuned: warm-started by imitating the planner's training episodes, then a cautious
    # fine-tune (train/ppo_bc_slot.yaml with warm_start.expert=planner: the shipped ppo_pl_*
    # models); from scratch PPO stands still (docs/probes.md, P1-P5). Slot view only: with
    # --view game add --set warm_start=null.
    "*":
      "*": &planner_warm_start
        action_type: continuous
        critic: local
        observation: local
        n_games: 64
        hyperparams:
          n_steps: 64
          batch_size: 2048
          n_epochs: 4
          learning_rate: 0.00005
          gae_lambda: 0.95
          clip_range: 0.1
          ent_coef: 0.0
          policy_kwargs: {net_arch: [128, 128]}
        warm_start: {expert: planner, n_states: 4000, epochs: 10, batch_size: 4096,
                     learning_rate: 0.001, log_std: -1.0}
        eval: {every: 50000}
        checkpoint_every: 50000

a2c:
  base:
    action_type: discrete
    hyperparams: {n_steps: 8}
  scenarios:
    # tuned: the planner warm start of ppo's entry, fine-tuned by A2C with a smaller learning
    # rate (5e-5 lost V over 300k game steps, 1e-5 kept it; docs/probes.md, A1-A2)
    "*":
      "*":
        <<: *planner_warm_start
        hyperparams:
          n_steps: 16
          learning_rate: 0.00001
          gae_lambda: 0.95
          ent_coef: 0.0
          policy_kwargs: {net_arch: [128, 128]}

sac:
  base: &off_policy
    action_type: continuous
    n_games: 16
    hyperparams: {learning_starts: 1000, batch_size: 256, train_freq: 1, gradient_steps: 1,
                  buffer_size: 300000}
  scenarios:
    iso:
      # tuned: a fixed entropy coefficient (auto stands still), 8 gradient steps per vector
      # step, 64 x 64 networks; train/defaults/sac_iso_K1.yaml; docs/probes.md, S3 and S4
      1:
        hyperparams: {gradient_steps: 8, ent_coef: 0.005, policy_kwargs: {net_arch: [64, 64]}}
        eval: {every: 10000}
        checkpoint_every: 10000

td3:
  base: *off_policy
  scenarios:
    iso:
      # tuned: SAC's K = 1 entry with Gaussian exploration noise of std 0.2 (0.1: 95 % at
      # 30k game steps; 0.2: 100 % at 40k); docs/probes.md, T1-T2
      1:
        hyperparams: {gradient_steps: 8, noise_type: normal, noise_std: 0.2,
                      policy_kwargs: {net_arch: [64, 64]}}
        eval: {every: 10000}
        checkpoint_every: 10000

mappo:
  # BenchMARL MAPPO: shared actor on the local view, centralized critic on the global state
  base: &on_policy_marl
    action_type: discrete
    observation: local
    n_games: 120
    hyperparams:
      frames_per_batch: 6000
      experiment: {lr: 0.0003, gamma: 0.99, on_policy_n_minibatch_iters: 4,
                   on_policy_minibatch_size: 1000}
      algorithm: {entropy_coef: 0.01}
      model: {num_cells: [128, 128]}
  scenarios:
    # tuned: a continuous actor warm-started by imitating the planner, then a cautious PPO
    # fine-tune, no aids (docs/probes.md, W1 to W5: iso K = 3 at 100 % and V 1.72 on held-out
    # states within 600,000 frames; K = 9 and dir K = 5, where the base stands still, deliver).
    # The base with the aids (train/aids_paper.yaml, --defaults base) is the recipe of the
    # shipped mappo_*.pt models.
    "*":
      "*": &marl_warm_start
        action_type: continuous
        aids: null
        warm_start: {expert: planner, n_states: 4000, epochs: 10, batch_size: 512,
                     learning_rate: 0.001, log_std: -1.0}
        hyperparams:
          experiment: {lr: 0.00003}
          algorithm: {entropy_coef: 0.0, clip_epsilon: 0.1}
        eval: {every: 120000}
    iso:
      # tuned: one pass over each batch instead of four, 2.2 times the frames/s at K = 9 with
      # the same held-out V after 600,000 frames and a higher one after the same minutes
      # (docs/probes.md, W2, W9, W12); in dir at K = 5 one pass cost 1.8 % of V (W3, W10)
      9:
        hyperparams:
          experiment: {on_policy_n_minibatch_iters: 1}

ippo:
  # BenchMARL IPPO: shared actor and critic, both on the local view
  base: *on_policy_marl
  scenarios:
    # tuned: MAPPO's planner warm start (docs/probes.md, IW1 to IW4: iso K = 9 at 100 % and V
    # 0.99 x the baseline's on held-out states after 600,000 frames; iso K = 3, dir and dir-jam
    # K = 5 above the baseline); it replaces the aids entry at iso K = 3 (I1: 99.7 %, V 0.89 x
    # after 1.5M frames)
    "*":
      "*": *marl_warm_start

maddpg:
  # BenchMARL MADDPG on the paper's MADDPG view, centralized critic on the state and all actions
  base:
    action_type: continuous
    observation: maddpg
    n_games: 60
    hyperparams: &off_policy_marl
      frames_per_batch: 6000
      experiment: {lr: 0.0003, gamma: 0.99, off_policy_n_optimizer_steps: 100,
                   off_policy_train_batch_size: 512, off_policy_memory_size: 300000}
      model: {num_cells: [128, 128]}
  scenarios:
    iso:
      # tuned: 250 updates of batch 512 per batch and the curriculum without the exchange bonus
      # (with it, success collapses after the bonus ends); docs/probes.md, D4, D8, D9
      1:
        hyperparams: {experiment: {off_policy_n_optimizer_steps: 250}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 48000}
      # tuned: K = 1's settings; 100 % and V 1.505 on held-out states after 1.44M frames
      # (docs/probes.md, D10, D11)
      3:
        hyperparams: {experiment: {off_policy_n_optimizer_steps: 250}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 96000}

masac:
  # BenchMARL MASAC on the local view, centralized critics on the global state
  base:
    action_type: continuous
    observation: local
    n_games: 60
    hyperparams: *off_policy_marl
  scenarios:
    iso:
      # tuned: a fixed entropy coefficient (the learned one from 1.0 stands still) and the
      # curriculum without the exchange bonus (the bonus era's peak falls after it ends);
      # docs/probes.md, Q1-Q7
      1:
        hyperparams: {algorithm: {fixed_alpha: true, alpha_init: 0.005}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 50000}

set-mappo:
  base:
    # the K of the stages: --agents 1-9 (a list or a range; hyperparams.stage_agents)
    # tuned: a continuous actor warm-started by imitating the planner at every stage K, then a
    # cautious PPO fine-tune (docs/scaling.md, S1 to S4: the discrete actions nearest to the
    # planner's deliver in 15 % of iso K = 3 states; from scratch the set actor's V stays near
    # half the baseline's)
    action_type: continuous
    warm_start: {expert: planner, n_states: 1500, epochs: 4, batch_size: 512}
    hyperparams: {stage_steps: 50000, lr: 0.00003, clip: 0.1, ent_coef: 0.0}
    eval: {every: 225000, n_states: 100}
